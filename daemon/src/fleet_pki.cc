#include "privauctiond/fleet_pki.h"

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

#include <cerrno>
#include <cstring>
#include <utility>
#include <vector>

#include "privauctiond/net/openssl_ptr.h"
#include "privauctiond/net/tls_identity.h"

namespace privauctiond {
namespace {

using privauction::Result;
using privauction::Status;

using BioPtr = net::OpensslPtr<BIO, BIO_free_all>;
using BignumPtr = net::OpensslPtr<BIGNUM, BN_free>;
using ExtensionPtr = net::OpensslPtr<X509_EXTENSION, X509_EXTENSION_free>;
using GeneralNamesPtr = net::OpensslPtr<GENERAL_NAMES, GENERAL_NAMES_free>;
using KeyPtr = net::OpensslPtr<EVP_PKEY, EVP_PKEY_free>;
using RequestPtr = net::OpensslPtr<X509_REQ, X509_REQ_free>;
using X509Ptr = net::OpensslPtr<X509, X509_free>;

void FreeExtensions(STACK_OF(X509_EXTENSION) * exts) {
  sk_X509_EXTENSION_pop_free(exts, X509_EXTENSION_free);
}
using ExtensionsPtr = net::OpensslPtr<STACK_OF(X509_EXTENSION), FreeExtensions>;

constexpr size_t kMaxCommonNameBytes = 64;  // ub-common-name, RFC 5280
constexpr int64_t kHour = 3600;
constexpr int64_t kDay = 24 * kHour;
constexpr mode_t kDirMode = 0700;
constexpr mode_t kPublicFileMode = 0644;
constexpr int kMinSecurityBits = 112;  // RSA 2048 and up, EC P-256 and up
constexpr size_t kMaxRequestBytes = 64 * 1024;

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

// InvalidArgument for input that OpenSSL refused (a file, a request), queue emptied as above.
Status BadInput(const std::string& what) {
  Status s = SslError(what);
  return Status::InvalidArgument(s.message());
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

using GeneralNamesPtr = net::OpensslPtr<GENERAL_NAMES, GENERAL_NAMES_free>;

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

Status AddCommonName(X509_NAME* name, const std::string& cn, const std::string& owner) {
  const auto* bytes = reinterpret_cast<const unsigned char*>(cn.data());
  if (X509_NAME_add_entry_by_NID(name, NID_commonName, MBSTRING_UTF8, bytes,
                                 static_cast<int>(cn.size()), -1, 0) != 1) {
    return SslError("cannot set subject CN for " + owner);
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
  PA_RETURN_IF_ERROR(AddCommonName(X509_get_subject_name(cert.get()), spec.common_name, owner));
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

BioPtr ReadBio(const std::string& pem) {
  return BioPtr(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
}

// The subject CN of `name`, or "" if it has none.
std::string CommonNameOf(const X509_NAME* name) {
  const int index = X509_NAME_get_index_by_NID(name, NID_commonName, -1);
  if (index < 0) return "";
  const ASN1_STRING* s = X509_NAME_ENTRY_get_data(X509_NAME_get_entry(name, index));
  return std::string(reinterpret_cast<const char*>(ASN1_STRING_get0_data(s)),
                     static_cast<size_t>(ASN1_STRING_length(s)));
}

// The single DNS name of a request's subjectAltName extension.
Result<std::string> RequestedDnsName(X509_REQ* req) {
  const ExtensionsPtr exts(X509_REQ_get_extensions(req));
  if (exts == nullptr) {
    ERR_clear_error();
    return Status::InvalidArgument("pki: the request asks for no subjectAltName");
  }
  const GeneralNamesPtr sans(static_cast<GENERAL_NAMES*>(
      X509V3_get_d2i(exts.get(), NID_subject_alt_name, nullptr, nullptr)));
  if (sans == nullptr) {
    ERR_clear_error();
    return Status::InvalidArgument("pki: the request asks for no subjectAltName");
  }
  if (sk_GENERAL_NAME_num(sans.get()) != 1) {
    return Status::InvalidArgument("pki: the request's subjectAltName must hold exactly one name");
  }
  const GENERAL_NAME* name = sk_GENERAL_NAME_value(sans.get(), 0);
  if (name->type != GEN_DNS) {
    return Status::InvalidArgument("pki: the request's subjectAltName is not a DNS name");
  }
  const ASN1_IA5STRING* s = name->d.dNSName;
  return std::string(reinterpret_cast<const char*>(ASN1_STRING_get0_data(s)),
                     static_cast<size_t>(ASN1_STRING_length(s)));
}

Result<RequestPtr> ParseRequest(const std::string& csr_pem) {
  if (csr_pem.size() > kMaxRequestBytes) {
    return Status::InvalidArgument("pki: the request is larger than 64 KiB");
  }
  BioPtr bio = ReadBio(csr_pem);
  RequestPtr req(bio ? PEM_read_bio_X509_REQ(bio.get(), nullptr, nullptr, nullptr) : nullptr);
  if (req == nullptr) return BadInput("not a PEM certificate request");
  EVP_PKEY* pub = X509_REQ_get0_pubkey(req.get());
  if (pub == nullptr) return BadInput("the request carries no usable public key");
  if (X509_REQ_verify(req.get(), pub) != 1) {
    return BadInput("the request's signature does not verify with its own key");
  }
  if (EVP_PKEY_get_security_bits(pub) < kMinSecurityBits) {
    return Status::InvalidArgument("pki: the request's key is too weak (" +
                                   std::to_string(EVP_PKEY_get_security_bits(pub)) +
                                   " bits of security, at least 112 needed)");
  }
  return req;
}

// A parsed request whose checks (CheckCertificateRequest) passed, and the id it names.
struct CheckedRequest {
  RequestPtr req;
  std::string peer_id;
};

Result<CheckedRequest> ParseAndCheckRequest(const std::string& csr_pem) {
  PA_ASSIGN_OR_RETURN(RequestPtr req, ParseRequest(csr_pem));
  PA_ASSIGN_OR_RETURN(std::string id, RequestedDnsName(req.get()));
  if (Status s = net::ValidatePeerId(id); !s.ok()) {
    return Status::InvalidArgument("pki: the request names no valid peer id: " + s.message());
  }
  const std::string cn = CommonNameOf(X509_REQ_get_subject_name(req.get()));
  if (!cn.empty() && cn != id) {
    return Status::InvalidArgument("pki: the request's subject CN differs from its peer id " + id);
  }
  return CheckedRequest{std::move(req), std::move(id)};
}

Status CheckValidDays(int valid_days, const std::string& owner) {
  if (valid_days < 1 || valid_days > kMaxCertValidDays) {
    return Status::InvalidArgument("pki: valid days for " + owner + " must be 1 to 3650");
  }
  return Status::Ok();
}

}  // namespace

void WipeSecret(std::string& s) {
  OPENSSL_cleanse(s.data(), s.size());
  s.clear();
}

LeafSpec FleetLeafSpec(const std::string& peer_id, int valid_days) {
  LeafSpec spec;
  spec.peer_id = peer_id;
  spec.not_before_s = -kHour;
  spec.not_after_s = static_cast<int64_t>(valid_days) * kDay;
  return spec;
}

Result<CertificateRequest> MakeCertificateRequest(const std::string& peer_id) {
  PA_RETURN_IF_ERROR(net::ValidatePeerId(peer_id));
  PA_ASSIGN_OR_RETURN(KeyPtr key, GenerateKey(peer_id));
  RequestPtr req(X509_REQ_new());
  if (req == nullptr || X509_REQ_set_version(req.get(), 0) != 1) {  // 0: PKCS#10 v1
    return SslError("cannot create a request for " + peer_id);
  }
  PA_RETURN_IF_ERROR(AddCommonName(X509_REQ_get_subject_name(req.get()), peer_id, peer_id));
  if (X509_REQ_set_pubkey(req.get(), key.get()) != 1) {
    return SslError("cannot set the request's public key for " + peer_id);
  }
  X509V3_CTX ctx;
  X509V3_set_ctx(&ctx, nullptr, nullptr, req.get(), nullptr, 0);
  ExtensionsPtr exts(sk_X509_EXTENSION_new_null());
  ExtensionPtr san(X509V3_EXT_nconf_nid(nullptr, &ctx, NID_subject_alt_name,
                                        ("DNS:" + peer_id).c_str()));
  if (exts == nullptr || san == nullptr || sk_X509_EXTENSION_push(exts.get(), san.get()) == 0) {
    return SslError("cannot add subjectAltName to the request for " + peer_id);
  }
  san.release();  // owned by exts now
  if (X509_REQ_add_extensions(req.get(), exts.get()) != 1 ||
      X509_REQ_sign(req.get(), key.get(), EVP_sha256()) <= 0) {
    return SslError("cannot sign the request for " + peer_id);
  }
  BioPtr bio(BIO_new(BIO_s_mem()));
  if (bio == nullptr || PEM_write_bio_X509_REQ(bio.get(), req.get()) != 1) {
    return SslError("cannot encode the request for " + peer_id);
  }
  CertificateRequest out;
  out.peer_id = peer_id;
  PA_ASSIGN_OR_RETURN(out.csr_pem, BioContents(bio.get(), "the request for " + peer_id));
  PA_ASSIGN_OR_RETURN(out.key_pem, KeyToPem(key.get(), peer_id));
  return out;
}

Result<std::string> CheckCertificateRequest(const std::string& csr_pem) {
  PA_ASSIGN_OR_RETURN(CheckedRequest checked, ParseAndCheckRequest(csr_pem));
  return std::move(checked.peer_id);
}

struct FleetCa::Impl {
  KeyPtr key;
  X509Ptr cert;
  std::string cert_pem;

  // A leaf for subject_key as spec says (validated by the caller).
  Result<X509Ptr> IssueFor(const LeafSpec& spec, EVP_PKEY* subject_key) const {
    CertSpec c;
    c.owner = spec.peer_id;
    c.common_name = spec.common_name.empty() ? spec.peer_id : spec.common_name;
    c.subject_key = subject_key;
    c.issuer_cert = cert.get();
    c.issuer_key = key.get();
    c.not_before = spec.not_before_s;
    c.not_after = spec.not_after_s;
    c.extensions = {{NID_basic_constraints, "critical,CA:FALSE"},
                    {NID_key_usage, "critical,digitalSignature"},
                    {NID_ext_key_usage, "serverAuth,clientAuth"},
                    {NID_subject_key_identifier, "hash"},
                    {NID_authority_key_identifier, "keyid:always"}};
    if (spec.dns_san) {
      c.dns_names.push_back(spec.peer_id);
      c.dns_names.insert(c.dns_names.end(), spec.extra_dns_names.begin(),
                         spec.extra_dns_names.end());
    }
    return BuildCert(c);
  }
};

FleetCa::FleetCa(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FleetCa::FleetCa(FleetCa&& other) noexcept = default;
FleetCa& FleetCa::operator=(FleetCa&& other) noexcept = default;
FleetCa::~FleetCa() = default;

Result<FleetCa> FleetCa::Create(const std::string& name) {
  if (name.empty() || name.size() > kMaxCommonNameBytes) {
    return Status::InvalidArgument("pki: CA name must be 1 to 64 bytes");
  }
  const std::string owner = "CA " + name;
  PA_ASSIGN_OR_RETURN(KeyPtr key, GenerateKey(owner));
  CertSpec spec;
  spec.owner = owner;
  spec.common_name = name;
  spec.subject_key = key.get();
  spec.issuer_key = key.get();
  spec.not_before = -kHour;
  spec.not_after = kMaxCertValidDays * kDay;
  spec.extensions = {{NID_basic_constraints, "critical,CA:TRUE"},
                     {NID_key_usage, "critical,keyCertSign,cRLSign"},
                     {NID_subject_key_identifier, "hash"}};
  PA_ASSIGN_OR_RETURN(X509Ptr cert, BuildCert(spec));
  PA_ASSIGN_OR_RETURN(std::string pem, CertToPem(cert.get(), owner));
  return FleetCa(std::make_unique<Impl>(Impl{std::move(key), std::move(cert), std::move(pem)}));
}

Result<FleetCa> FleetCa::FromPem(const std::string& cert_pem, const std::string& key_pem) {
  BioPtr cert_bio = ReadBio(cert_pem);
  X509Ptr cert(cert_bio ? PEM_read_bio_X509(cert_bio.get(), nullptr, nullptr, nullptr) : nullptr);
  if (cert == nullptr) return BadInput("the CA certificate is not a PEM certificate");
  if (X509_check_ca(cert.get()) != 1) {
    return Status::InvalidArgument("pki: the CA certificate is not a CA (basicConstraints)");
  }
  BioPtr key_bio = ReadBio(key_pem);
  KeyPtr key(key_bio ? PEM_read_bio_PrivateKey(key_bio.get(), nullptr, nullptr, nullptr)
                     : nullptr);
  if (key == nullptr) return BadInput("the CA key is not an unencrypted PEM private key");
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    return BadInput("the CA key does not match the CA certificate");
  }
  PA_ASSIGN_OR_RETURN(std::string pem, CertToPem(cert.get(), "the CA"));
  return FleetCa(std::make_unique<Impl>(Impl{std::move(key), std::move(cert), std::move(pem)}));
}

Result<FleetCa> FleetCa::Load(const std::string& dir) {
  const std::string key_path = dir + "/ca.key";
  struct stat st;
  if (stat(key_path.c_str(), &st) != 0) return SysError("cannot read " + key_path, errno);
  if ((st.st_mode & 077) != 0) {
    return Status::FailedPrecondition("pki: " + key_path +
                                      " is accessible to group or others (chmod 600 it)");
  }
  PA_ASSIGN_OR_RETURN(std::string cert_pem, net::ReadTextFile(dir + "/ca.pem"));
  PA_ASSIGN_OR_RETURN(std::string key_pem, net::ReadTextFile(key_path));
  Result<FleetCa> ca = FromPem(cert_pem, key_pem);
  WipeSecret(key_pem);
  if (!ca.ok()) return Status::InvalidArgument(ca.status().message() + " (in " + dir + ")");
  return ca;
}

const std::string& FleetCa::cert_pem() const {
  static const std::string kEmpty;
  return impl_ != nullptr ? impl_->cert_pem : kEmpty;
}

Status FleetCa::Save(const std::string& dir) const {
  if (impl_ == nullptr) return Status::FailedPrecondition("pki: FleetCa was moved from");
  PA_RETURN_IF_ERROR(EnsurePrivateDirectory(dir));
  PA_ASSIGN_OR_RETURN(std::string key_pem, KeyToPem(impl_->key.get(), "the CA"));
  Status s = WritePemFile(dir + "/ca.key", key_pem, FileSecrecy::kSecret, Replace::kNo);
  WipeSecret(key_pem);
  PA_RETURN_IF_ERROR(s);
  return WritePemFile(dir + "/ca.pem", impl_->cert_pem, FileSecrecy::kPublic);
}

Result<PemCredential> FleetCa::Issue(const LeafSpec& spec) const {
  PA_RETURN_IF_ERROR(net::ValidatePeerId(spec.peer_id));
  if (impl_ == nullptr) return Status::FailedPrecondition("pki: FleetCa was moved from");
  if (spec.common_name.size() > kMaxCommonNameBytes) {
    return Status::InvalidArgument("pki: common name for " + spec.peer_id + " exceeds 64 bytes");
  }
  if (spec.not_after_s <= spec.not_before_s) {
    return Status::InvalidArgument("pki: the validity window for " + spec.peer_id + " is empty");
  }
  PA_ASSIGN_OR_RETURN(KeyPtr key, GenerateKey(spec.peer_id));
  PA_ASSIGN_OR_RETURN(X509Ptr cert, impl_->IssueFor(spec, key.get()));
  PemCredential cred;
  PA_ASSIGN_OR_RETURN(cred.cert_pem, CertToPem(cert.get(), spec.peer_id));
  PA_ASSIGN_OR_RETURN(cred.key_pem, KeyToPem(key.get(), spec.peer_id));
  return cred;
}

Result<std::string> FleetCa::SignRequest(const std::string& csr_pem, int valid_days,
                                         const std::string& expected_id,
                                         std::string* peer_id) const {
  if (impl_ == nullptr) return Status::FailedPrecondition("pki: FleetCa was moved from");
  PA_ASSIGN_OR_RETURN(CheckedRequest checked, ParseAndCheckRequest(csr_pem));
  const std::string& id = checked.peer_id;
  if (!expected_id.empty() && id != expected_id) {
    return Status::InvalidArgument("pki: the request names " + id + ", not " + expected_id);
  }
  PA_RETURN_IF_ERROR(CheckValidDays(valid_days, id));
  PA_ASSIGN_OR_RETURN(X509Ptr cert, impl_->IssueFor(FleetLeafSpec(id, valid_days),
                                                    X509_REQ_get0_pubkey(checked.req.get())));
  if (peer_id != nullptr) *peer_id = id;
  return CertToPem(cert.get(), id);
}

Status EnsurePrivateDirectory(const std::string& dir) {
  if (dir.empty()) return Status::InvalidArgument("pki: the directory name is empty");
  if (mkdir(dir.c_str(), kDirMode) != 0 && errno != EEXIST) {
    return SysError("cannot create directory " + dir, errno);
  }
  struct stat st;
  if (stat(dir.c_str(), &st) != 0) return SysError("cannot stat " + dir, errno);
  if (!S_ISDIR(st.st_mode)) {
    return Status::FailedPrecondition("pki: " + dir + " is not a directory");
  }
  return Status::Ok();
}

// The temporary file is created with mode 0600 (mkostemp), so a secret file is never readable
// by others at any moment; a public file is then widened to exactly 0644.
Status WritePemFile(const std::string& path, const std::string& content, FileSecrecy secrecy,
                    Replace replace) {
  std::string tmp = path + ".tmp.XXXXXX";
  const int fd = mkostemp(tmp.data(), O_CLOEXEC);
  if (fd < 0) return SysError("cannot create a temporary file for " + path, errno);
  int err = 0;
  if (secrecy == FileSecrecy::kPublic && fchmod(fd, kPublicFileMode) != 0) err = errno;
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
  if (err == 0 && replace == Replace::kNo) {
    // link() never replaces: it fails with EEXIST if path exists, atomically.
    if (link(tmp.c_str(), path.c_str()) != 0) err = errno;
    unlink(tmp.c_str());
    if (err == EEXIST) {
      return Status::FailedPrecondition("pki: " + path + " exists; refusing to replace it");
    }
    return err == 0 ? Status::Ok() : SysError("cannot write " + path, err);
  }
  if (err == 0 && rename(tmp.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    unlink(tmp.c_str());
    return SysError("cannot write " + path, err);
  }
  return Status::Ok();
}

}  // namespace privauctiond
