// TestPki over the product PKI (privauctiond/fleet_pki.h): only the checks of the test-only
// options and the flat fleet directory are here; every OpenSSL call is in fleet_pki.cc.
#include "privauction/testkit/pki.h"

#include <algorithm>
#include <set>
#include <utility>

#include "privauctiond/net/tls_identity.h"

namespace privauction::testkit {
namespace {

using privauction::Result;
using privauction::Status;
using privauctiond::FileSecrecy;

constexpr int64_t kHour = 3600;
constexpr int64_t kDay = 24 * kHour;

// Wipes the private keys of `creds` when it goes out of scope, however the scope is left.
class KeyWiper {
 public:
  explicit KeyWiper(std::vector<PemCredential>& creds) : creds_(creds) {}
  KeyWiper(const KeyWiper&) = delete;
  KeyWiper& operator=(const KeyWiper&) = delete;
  ~KeyWiper() {
    for (PemCredential& cred : creds_) privauctiond::WipeSecret(cred.key_pem);
  }

 private:
  std::vector<PemCredential>& creds_;
};

}  // namespace

TestPki::TestPki(privauctiond::FleetCa ca) : ca_(std::move(ca)) {}
TestPki::TestPki(TestPki&& other) noexcept = default;
TestPki& TestPki::operator=(TestPki&& other) noexcept = default;
TestPki::~TestPki() = default;

Result<TestPki> TestPki::Create(const std::string& ca_name) {
  PA_ASSIGN_OR_RETURN(privauctiond::FleetCa ca, privauctiond::FleetCa::Create(ca_name));
  return TestPki(std::move(ca));
}

const std::string& TestPki::ca_cert_pem() const { return ca_.cert_pem(); }

Result<PemCredential> TestPki::Issue(const std::string& peer_id, const IssueOptions& opts) const {
  PA_RETURN_IF_ERROR(privauctiond::net::ValidatePeerId(peer_id));
  if (ca_.cert_pem().empty()) return Status::FailedPrecondition("pki: TestPki was moved from");
  const bool fixed_window = opts.expired || opts.not_yet_valid;
  if (!fixed_window && (opts.valid_days < 1 || opts.valid_days > kMaxValidDays)) {
    return Status::InvalidArgument("pki: valid_days for " + peer_id + " must be 1 to 3650");
  }
  privauctiond::LeafSpec spec = privauctiond::FleetLeafSpec(peer_id, opts.valid_days);
  spec.common_name = opts.common_name;
  spec.dns_san = opts.dns_san;
  for (const std::string& n : opts.extra_dns_names) {
    const bool ascii = std::all_of(n.begin(), n.end(), [](char c) {
      return static_cast<unsigned char>(c) < 0x80;
    });
    if (n.empty() || n.size() > 253 || !ascii) {
      return Status::InvalidArgument("pki: an extra DNS name for " + peer_id +
                                     " must be 1 to 253 bytes of 7-bit ASCII");
    }
  }
  spec.extra_dns_names = opts.extra_dns_names;
  if (opts.expired) {
    spec.not_before_s = -2 * kDay;
    spec.not_after_s = -kDay;
  }
  if (opts.not_yet_valid) {
    spec.not_before_s = kDay;
    spec.not_after_s = 2 * kDay;
  }
  return ca_.Issue(spec);
}

Status TestPki::WriteFleet(const std::string& dir, const std::vector<std::string>& peer_ids) const {
  if (dir.empty()) return Status::InvalidArgument("pki: fleet directory is empty");
  if (ca_.cert_pem().empty()) return Status::FailedPrecondition("pki: TestPki was moved from");
  std::set<std::string> seen;
  for (const std::string& id : peer_ids) {
    PA_RETURN_IF_ERROR(privauctiond::net::ValidatePeerId(id));
    if (id == "ca") return Status::InvalidArgument("pki: peer id \"ca\" collides with ca.pem");
    if (!seen.insert(id).second) {
      return Status::InvalidArgument("pki: duplicate peer id \"" + id + "\"");
    }
  }

  std::vector<PemCredential> creds;
  KeyWiper wiper(creds);
  creds.reserve(peer_ids.size());
  for (const std::string& id : peer_ids) {
    PA_ASSIGN_OR_RETURN(PemCredential cred, Issue(id));
    creds.push_back(std::move(cred));
  }

  PA_RETURN_IF_ERROR(privauctiond::EnsurePrivateDirectory(dir));
  PA_RETURN_IF_ERROR(privauctiond::WritePemFile(dir + "/ca.pem", ca_.cert_pem(),
                                                FileSecrecy::kPublic));
  for (size_t i = 0; i < peer_ids.size(); ++i) {
    const std::string base = dir + "/" + peer_ids[i];
    PA_RETURN_IF_ERROR(privauctiond::WritePemFile(base + ".pem", creds[i].cert_pem,
                                                  FileSecrecy::kPublic));
    PA_RETURN_IF_ERROR(privauctiond::WritePemFile(base + ".key", creds[i].key_pem,
                                                  FileSecrecy::kSecret));
  }
  return Status::Ok();
}

}  // namespace privauction::testkit
