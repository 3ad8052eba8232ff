#include "privauction/testkit/pki.h"
#include "privauctiond/net/openssl_ptr.h"
#include "privauctiond/net/tls_identity.h"

#include <fcntl.h>
#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <set>
#include <utility>

namespace privauction::testkit {
namespace {

using privauction::Result;
using privauction::Status;

using BioPtr = privauctiond::net::OpensslPtr<BIO, BIO_free_all>;
using BignumPtr = privauctiond::net::OpensslPtr<BIGNUM, BN_free>;
using ExtensionPtr = privauctiond::net::OpensslPtr<X509_EXTENSION, X509_EXTENSION_free>;
using KeyPtr = privauctiond::net::OpensslPtr<EVP_PKEY, EVP_PKEY_free>;
using X509Ptr = privauctiond::net::OpensslPtr<X509, X509_free>;

constexpr size_t kMaxCommonNameBytes = 64;  // ub-common-name, RFC 5280
constexpr int64_t kHour = 3600;
constexpr int64_t kDay = 24 * kHour;
constexpr mode_t kDirMode = 0700;
constexpr mode_t kPublicFileMode = 0644;

// An Internal error naming `what`, with OpenSSL's reason for the oldest queued error (reasons
// name a failed check, never key bytes). Empties this thread's OpenSSL error queue so that
// stale entries cannot confuse later TLS calls.
Status SslError(const std::string& what) {
  std::string message = "pki: " + what;
  if (const unsigned long err = ERR_peek_error(); err != 0) {
    const char* reason = ERR_reason_error_string(err);
    message += std::string(" (openssl: ") + (reason != nullptr ? reason : "unknown") + ")";
  }
  ERR_clear_error();
  return Status::Internal(std::move(message));
}

// An Internal error naming `what` and the errno value `err`.
Status SysError(const std::string& what, int err) {
  return Status::Internal("pki: " + what + ": " + std::strerror(err));
}

Result<KeyPtr> GenerateKey(const std::string& owner) {
  KeyPtr key(EVP_EC_gen("P-256"));
  if (key == nullptr) return SslError("cannot generate EC P-256 key for " + owner);
  return key;
}

// What BuildCert puts in a certificate.
struct CertSpec {
  std::string owner;  // names the certificate in error messages
  std::string common_name;
  EVP_PKEY* subject_key = nullptr;
  X509* issuer_cert = nullptr;  // nullptr: self-signed
  EVP_PKEY* issuer_key = nullptr;
  int64_t not_before = 0;  // seconds from now
  int64_t not_after = 0;
  std::vector<std::pair<int, std::string>> extensions;  // (NID, X509V3 config value)
  std::vector<std::string> dns_names;  // nonempty: a subjectAltName of these DNS names, raw
};

using GeneralNamesPtr = privauctiond::net::OpensslPtr<GENERAL_NAMES, GENERAL_NAMES_free>;

// A subjectAltName of raw DNS names (not through the X509V3 config syntax, which would read
// commas and escapes in them).
Status AddDnsNames(X509* cert, const std::vector<std::string>& names, const std::string& owner) {
  GeneralNamesPtr sans(GENERAL_NAMES_new());
  if (sans == nullptr) return SslError("cannot build subjectAltName for " + owner);
  for (const std::string& n : names) {
    GENERAL_NAME* g = GENERAL_NAME_new();
    ASN1_IA5STRING* s = ASN1_IA5STRING_new();
    if (g == nullptr || s == nullptr ||
        ASN1_STRING_set(s, n.data(), static_cast<int>(n.size())) != 1) {
      GENERAL_NAME_free(g);
      ASN1_IA5STRING_free(s);
      return SslError("cannot build subjectAltName for " + owner);
    }
    GENERAL_NAME_set0_value(g, GEN_DNS, s);
    if (sk_GENERAL_NAME_push(sans.get(), g) <= 0) {
      GENERAL_NAME_free(g);
      return SslError("cannot build subjectAltName for " + owner);
    }
  }
  if (X509_add1_ext_i2d(cert, NID_subject_alt_name, sans.get(), 0, X509V3_ADD_DEFAULT) != 1) {
    return SslError("cannot add subjectAltName to certificate for " + owner);
  }
  return Status::Ok();
}

Status SetRandomSerial(X509* cert, const std::string& owner) {
  unsigned char bytes[16];
  BignumPtr serial;
  do {
    if (RAND_bytes(bytes, sizeof(bytes)) != 1) return SslError("cannot draw serial for " + owner);
    serial.reset(BN_bin2bn(bytes, sizeof(bytes), nullptr));
    if (serial == nullptr) return SslError("cannot draw serial for " + owner);
  } while (BN_is_zero(serial.get()));
  if (BN_to_ASN1_INTEGER(serial.get(), X509_get_serialNumber(cert)) == nullptr) {
    return SslError("cannot set serial for " + owner);
  }
  return Status::Ok();
}

Result<X509Ptr> BuildCert(const CertSpec& spec) {
  const std::string& owner = spec.owner;
  X509Ptr cert(X509_new());
  if (cert == nullptr || X509_set_version(cert.get(), X509_VERSION_3) != 1) {
    return SslError("cannot create certificate for " + owner);
  }
  PA_RETURN_IF_ERROR(SetRandomSerial(cert.get(), owner));

  X509_NAME* subject = X509_get_subject_name(cert.get());
  const auto* cn = reinterpret_cast<const unsigned char*>(spec.common_name.data());
  if (X509_NAME_add_entry_by_NID(subject, NID_commonName, MBSTRING_UTF8, cn,
                                 static_cast<int>(spec.common_name.size()), -1, 0) != 1) {
    return SslError("cannot set subject CN for " + owner);
  }
  X509* issuer = spec.issuer_cert != nullptr ? spec.issuer_cert : cert.get();
  if (X509_set_issuer_name(cert.get(), X509_get_subject_name(issuer)) != 1) {
    return SslError("cannot set issuer for " + owner);
  }
  if (X509_gmtime_adj(X509_getm_notBefore(cert.get()), static_cast<long>(spec.not_before)) ==
          nullptr ||
      X509_gmtime_adj(X509_getm_notAfter(cert.get()), static_cast<long>(spec.not_after)) ==
          nullptr) {
    return SslError("cannot set validity for " + owner);
  }
  if (X509_set_pubkey(cert.get(), spec.subject_key) != 1) {
    return SslError("cannot set public key for " + owner);
  }

  // The subject key identifier is computed from the public key set above; the authority key
  // identifier is copied from the issuer's subject key identifier.
  X509V3_CTX ctx;
  X509V3_set_ctx(&ctx, issuer, cert.get(), nullptr, nullptr, 0);
  for (const auto& [nid, value] : spec.extensions) {
    ExtensionPtr ext(X509V3_EXT_nconf_nid(nullptr, &ctx, nid, value.c_str()));
    if (ext == nullptr || X509_add_ext(cert.get(), ext.get(), -1) != 1) {
      return SslError(std::string("cannot add ") + OBJ_nid2sn(nid) + " to certificate for " +
                      owner);
    }
  }
  if (!spec.dns_names.empty()) PA_RETURN_IF_ERROR(AddDnsNames(cert.get(), spec.dns_names, owner));
  if (X509_sign(cert.get(), spec.issuer_key, EVP_sha256()) <= 0) {
    return SslError("cannot sign certificate for " + owner);
  }
  return cert;
}

// The contents of a memory BIO as a string (one allocation, no intermediate copies).
Result<std::string> BioContents(BIO* bio, const std::string& what) {
  char* data = nullptr;
  const long size = BIO_get_mem_data(bio, &data);
  if (size <= 0 || data == nullptr) return SslError("cannot encode " + what);
  return std::string(data, static_cast<size_t>(size));
}

Result<std::string> CertToPem(X509* cert, const std::string& owner) {
  BioPtr bio(BIO_new(BIO_s_mem()));
  if (bio == nullptr || PEM_write_bio_X509(bio.get(), cert) != 1) {
    return SslError("cannot encode certificate for " + owner);
  }
  return BioContents(bio.get(), "certificate for " + owner);
}

Result<std::string> KeyToPem(EVP_PKEY* key, const std::string& owner) {
  BioPtr bio(BIO_new(BIO_s_secmem()));  // wiped when freed
  if (bio == nullptr ||
      PEM_write_bio_PrivateKey(bio.get(), key, nullptr, nullptr, 0, nullptr, nullptr) != 1) {
    return SslError("cannot encode private key for " + owner);
  }
  return BioContents(bio.get(), "private key for " + owner);
}

// Writes `content` to `path` through a temporary file in the same directory, renamed into
// place. The temporary file is created with mode 0600 (mkostemp), so a secret file is never
// readable by others at any moment; a public file is then widened to exactly 0644.
Status WriteFile(const std::string& path, const std::string& content, bool secret) {
  std::string tmp = path + ".tmp.XXXXXX";
  const int fd = mkostemp(tmp.data(), O_CLOEXEC);
  if (fd < 0) return SysError("cannot create a temporary file for " + path, errno);
  int err = 0;
  if (!secret && fchmod(fd, kPublicFileMode) != 0) err = errno;
  for (size_t done = 0; err == 0 && done < content.size();) {
    const ssize_t n = write(fd, content.data() + done, content.size() - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
    } else if (n == 0 || errno != EINTR) {
      err = n == 0 ? EIO : errno;
    }
  }
  if (err == 0 && fsync(fd) != 0) err = errno;
  if (close(fd) != 0 && err == 0) err = errno;
  if (err == 0 && rename(tmp.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    unlink(tmp.c_str());
    return SysError("cannot write " + path, err);
  }
  return Status::Ok();
}

// Wipes the private keys of `creds` when it goes out of scope, however the scope is left.
class KeyWiper {
 public:
  explicit KeyWiper(std::vector<PemCredential>& creds) : creds_(creds) {}
  KeyWiper(const KeyWiper&) = delete;
  KeyWiper& operator=(const KeyWiper&) = delete;
  ~KeyWiper() {
    for (PemCredential& cred : creds_) OPENSSL_cleanse(cred.key_pem.data(), cred.key_pem.size());
  }

 private:
  std::vector<PemCredential>& creds_;
};

}  // namespace

struct TestPki::Ca {
  KeyPtr key;
  X509Ptr cert;
  std::string cert_pem;
};

TestPki::TestPki(std::unique_ptr<Ca> ca) : ca_(std::move(ca)) {}
TestPki::TestPki(TestPki&& other) noexcept = default;
TestPki& TestPki::operator=(TestPki&& other) noexcept = default;
TestPki::~TestPki() = default;

Result<TestPki> TestPki::Create(const std::string& ca_name) {
  if (ca_name.empty() || ca_name.size() > kMaxCommonNameBytes) {
    return Status::InvalidArgument("pki: CA name must be 1 to 64 bytes");
  }
  const std::string owner = "CA " + ca_name;
  PA_ASSIGN_OR_RETURN(KeyPtr key, GenerateKey(owner));
  CertSpec spec;
  spec.owner = owner;
  spec.common_name = ca_name;
  spec.subject_key = key.get();
  spec.issuer_key = key.get();
  spec.not_before = -kHour;
  spec.not_after = kMaxValidDays * kDay;
  spec.extensions = {{NID_basic_constraints, "critical,CA:TRUE"},
                     {NID_key_usage, "critical,keyCertSign,cRLSign"},
                     {NID_subject_key_identifier, "hash"}};
  PA_ASSIGN_OR_RETURN(X509Ptr cert, BuildCert(spec));
  PA_ASSIGN_OR_RETURN(std::string pem, CertToPem(cert.get(), owner));
  return TestPki(std::make_unique<Ca>(Ca{std::move(key), std::move(cert), std::move(pem)}));
}

const std::string& TestPki::ca_cert_pem() const {
  static const std::string kEmpty;
  return ca_ != nullptr ? ca_->cert_pem : kEmpty;
}

Result<PemCredential> TestPki::Issue(const std::string& peer_id, const IssueOptions& opts) const {
  PA_RETURN_IF_ERROR(privauctiond::net::ValidatePeerId(peer_id));
  if (ca_ == nullptr) return Status::FailedPrecondition("pki: TestPki was moved from");
  if (opts.common_name.size() > kMaxCommonNameBytes) {
    return Status::InvalidArgument("pki: common name for " + peer_id + " exceeds 64 bytes");
  }
  if (!opts.expired && (opts.valid_days < 1 || opts.valid_days > kMaxValidDays)) {
    return Status::InvalidArgument("pki: valid_days for " + peer_id + " must be 1 to 3650");
  }
  for (const std::string& n : opts.extra_dns_names) {
    const bool ascii = std::all_of(n.begin(), n.end(), [](char c) {
      return static_cast<unsigned char>(c) < 0x80;
    });
    if (n.empty() || n.size() > 253 || !ascii) {
      return Status::InvalidArgument("pki: an extra DNS name for " + peer_id +
                                     " must be 1 to 253 bytes of 7-bit ASCII");
    }
  }
  PA_ASSIGN_OR_RETURN(KeyPtr key, GenerateKey(peer_id));
  CertSpec spec;
  spec.owner = peer_id;
  spec.common_name = opts.common_name.empty() ? peer_id : opts.common_name;
  spec.subject_key = key.get();
  spec.issuer_cert = ca_->cert.get();
  spec.issuer_key = ca_->key.get();
  spec.not_before = opts.expired ? -2 * kDay : -kHour;
  spec.not_after = opts.expired ? -kDay : opts.valid_days * kDay;
  spec.extensions = {{NID_basic_constraints, "critical,CA:FALSE"},
                     {NID_key_usage, "critical,digitalSignature"},
                     {NID_ext_key_usage, "serverAuth,clientAuth"},
                     {NID_subject_key_identifier, "hash"},
                     {NID_authority_key_identifier, "keyid:always"}};
  if (opts.dns_san) {
    spec.dns_names.push_back(peer_id);
    spec.dns_names.insert(spec.dns_names.end(), opts.extra_dns_names.begin(),
                          opts.extra_dns_names.end());
  }
  PA_ASSIGN_OR_RETURN(X509Ptr cert, BuildCert(spec));
  PemCredential cred;
  PA_ASSIGN_OR_RETURN(cred.cert_pem, CertToPem(cert.get(), peer_id));
  PA_ASSIGN_OR_RETURN(cred.key_pem, KeyToPem(key.get(), peer_id));
  return cred;
}

Status TestPki::WriteFleet(const std::string& dir, const std::vector<std::string>& peer_ids) const {
  if (dir.empty()) return Status::InvalidArgument("pki: fleet directory is empty");
  if (ca_ == nullptr) return Status::FailedPrecondition("pki: TestPki was moved from");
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

  if (mkdir(dir.c_str(), kDirMode) != 0 && errno != EEXIST) {
    return SysError("cannot create directory " + dir, errno);
  }
  struct stat st;
  if (stat(dir.c_str(), &st) != 0) return SysError("cannot stat " + dir, errno);
  if (!S_ISDIR(st.st_mode)) {
    return Status::FailedPrecondition("pki: " + dir + " is not a directory");
  }

  PA_RETURN_IF_ERROR(WriteFile(dir + "/ca.pem", ca_->cert_pem, /*secret=*/false));
  for (size_t i = 0; i < peer_ids.size(); ++i) {
    const std::string base = dir + "/" + peer_ids[i];
    PA_RETURN_IF_ERROR(WriteFile(base + ".pem", creds[i].cert_pem, /*secret=*/false));
    PA_RETURN_IF_ERROR(WriteFile(base + ".key", creds[i].key_pem, /*secret=*/true));
  }
  return Status::Ok();
}

}  // namespace privauction::testkit
