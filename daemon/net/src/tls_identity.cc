#include "privauctiond/net/tls_identity.h"

#include "privauctiond/net/openssl_ptr.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/ssl.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <unistd.h>

namespace privauctiond::net {

using privauction::Result;
using privauction::Status;
namespace ssl = boost::asio::ssl;

Status ValidatePeerId(const std::string& id) {
  if (id.empty() || id.size() > 63) {
    return Status::InvalidArgument("peer id must have 1 to 63 characters");
  }
  for (size_t i = 0; i < id.size(); ++i) {
    const char c = id[i];
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    const bool inner = i > 0 && i + 1 < id.size();
    if (!alnum && !((c == '-' || c == '.') && inner && id[i - 1] != '.')) {
      return Status::InvalidArgument(
          "peer id '" + id + "' may contain only a-z, 0-9, and '-' or '.' inside (no '..')");
    }
  }
  return Status::Ok();
}

Result<std::shared_ptr<ssl::context>> MakeMeshTlsContext(const TlsCredentials& c) {
  auto ctx = std::make_shared<ssl::context>(ssl::context::tls);
  SSL_CTX* native = ctx->native_handle();
  if (SSL_CTX_set_min_proto_version(native, TLS1_3_VERSION) != 1 ||
      SSL_CTX_set_max_proto_version(native, TLS1_3_VERSION) != 1) {
    return Status::Internal("tls: cannot restrict the protocol to TLS 1.3");
  }
  ctx->set_options(ssl::context::no_compression | ssl::context::single_dh_use);
  SSL_CTX_set_session_cache_mode(native, SSL_SESS_CACHE_OFF);
  SSL_CTX_set_num_tickets(native, 0);
  boost::system::error_code ec;
  ctx->add_certificate_authority(boost::asio::buffer(c.ca_pem), ec);
  if (ec) return Status::InvalidArgument("tls: cannot load the fleet CA certificate: " + ec.message());
  ctx->use_certificate_chain(boost::asio::buffer(c.cert_pem), ec);
  if (ec) return Status::InvalidArgument("tls: cannot load this peer's certificate: " + ec.message());
  ctx->use_private_key(boost::asio::buffer(c.key_pem), ssl::context::pem, ec);
  if (ec) return Status::InvalidArgument("tls: cannot load this peer's private key: " + ec.message());
  if (SSL_CTX_check_private_key(native) != 1) {
    ERR_clear_error();
    return Status::InvalidArgument("tls: the private key does not match the certificate");
  }
  ctx->set_verify_mode(ssl::verify_peer | ssl::verify_fail_if_no_peer_cert, ec);
  if (ec) return Status::Internal("tls: cannot set peer verification: " + ec.message());
  return ctx;
}

std::vector<std::string> CertificateDnsNames(X509* cert) {
  std::vector<std::string> names;
  if (cert == nullptr) return names;
  const OpensslPtr<GENERAL_NAMES, GENERAL_NAMES_free> sans(static_cast<GENERAL_NAMES*>(
      X509_get_ext_d2i(cert, NID_subject_alt_name, nullptr, nullptr)));
  if (sans == nullptr) return names;
  for (int i = 0; i < sk_GENERAL_NAME_num(sans.get()); ++i) {
    const GENERAL_NAME* name = sk_GENERAL_NAME_value(sans.get(), i);
    if (name->type != GEN_DNS) continue;
    const ASN1_IA5STRING* s = name->d.dNSName;
    names.emplace_back(reinterpret_cast<const char*>(ASN1_STRING_get0_data(s)),
                       static_cast<size_t>(ASN1_STRING_length(s)));
  }
  return names;
}

// Byte for byte, not X509_check_host: that one compares ASCII case-insensitively (a
// certificate for DNS:ROBOT-02 would name robot-02) and ignores a trailing dot.
bool CertificateNamesPeer(X509* cert, const std::string& peer_id) {
  if (cert == nullptr || peer_id.empty()) return false;
  for (const std::string& name : CertificateDnsNames(cert)) {
    if (name == peer_id) return true;
  }
  return false;
}

std::vector<int> FleetPeersNamed(X509* cert, const std::vector<std::string>& fleet) {
  std::vector<int> named;
  for (size_t p = 0; p < fleet.size(); ++p) {
    if (CertificateNamesPeer(cert, fleet[p])) named.push_back(static_cast<int>(p));
  }
  return named;
}

std::string EscapeForLog(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto b = static_cast<unsigned char>(c);
    if (b >= 0x20 && b < 0x7f && b != '\\') {
      out += c;
    } else {
      out += "\\x";
      out += kHex[b >> 4];
      out += kHex[b & 0xf];
    }
  }
  return out;
}

std::string DescribeDnsNames(X509* cert) {
  constexpr size_t kMaxNames = 8, kMaxBytes = 64;
  const std::vector<std::string> names = CertificateDnsNames(cert);
  if (names.empty()) return "none";
  std::string out;
  for (size_t i = 0; i < names.size() && i < kMaxNames; ++i) {
    if (i > 0) out += ", ";
    out += EscapeForLog(std::string_view(names[i]).substr(0, kMaxBytes));
    if (names[i].size() > kMaxBytes) out += "...";
  }
  if (names.size() > kMaxNames) out += ", ... (" + std::to_string(names.size()) + " names)";
  return out;
}

Result<std::string> ReadTextFile(const std::string& path) {
  constexpr size_t kMaxBytes = 16 << 20;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) return Status::InvalidArgument("cannot read " + path + ": " + std::strerror(errno));
  // One buffer, read into directly; when it must grow, the old one is wiped before it goes.
  // No stream buffers: a private key read here leaves no copy behind but the result.
  struct stat st {};
  size_t capacity = 4096;
  if (::fstat(fd, &st) == 0 && st.st_size > 0) {
    capacity = std::min(kMaxBytes, static_cast<size_t>(st.st_size)) + 1;  // + 1: sees the end
  }
  std::string out(capacity, '\0');
  size_t size = 0;
  const auto fail = [&](const std::string& why) {
    OPENSSL_cleanse(out.data(), out.size());
    ::close(fd);
    return Status::InvalidArgument(why);
  };
  while (true) {
    if (size == out.size()) {
      if (out.size() > kMaxBytes) return fail(path + ": larger than 16 MiB");
      std::string bigger(std::min(2 * out.size(), kMaxBytes + 1), '\0');
      std::memcpy(bigger.data(), out.data(), size);
      OPENSSL_cleanse(out.data(), out.size());
      out.swap(bigger);
    }
    const ssize_t n = ::read(fd, out.data() + size, out.size() - size);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail("error reading " + path + ": " + std::strerror(errno));
    if (n == 0) break;
    size += static_cast<size_t>(n);
  }
  ::close(fd);
  out.resize(size);  // shrinking keeps the buffer (and the bytes past the end are zeros)
  return out;
}

}  // namespace privauctiond::net
