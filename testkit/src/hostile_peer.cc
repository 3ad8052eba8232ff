#include "privauction/testkit/hostile_peer.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <deque>

#include "privauction/wire.h"

namespace privauction::testkit {

using privauctiond::net::EncodeLinkFrame;
using privauctiond::net::FrameDecoder;
using privauctiond::net::LinkFrame;
using privauctiond::net::LinkFrameType;
using Clock = std::chrono::steady_clock;

struct HostilePeer::Impl {
  SSL_CTX* ctx = nullptr;
  SSL_CTX* server_ctx = nullptr;
  SSL* ssl = nullptr;
  int fd = -1;
  bool alive = false;
  std::unique_ptr<FrameDecoder> decoder;
  std::deque<LinkFrame> in;
  ~Impl() {
    Reset();
    if (ctx) SSL_CTX_free(ctx);
    if (server_ctx) SSL_CTX_free(server_ctx);
  }
  void Reset() {
    if (ssl) SSL_free(ssl);
    if (fd >= 0) ::close(fd);
    ssl = nullptr;
    fd = -1;
    alive = false;
    in.clear();
    decoder.reset();
  }
};

HostilePeer::HostilePeer(Options o) : o_(std::move(o)), impl_(std::make_unique<Impl>()) {}
HostilePeer::~HostilePeer() = default;

bool HostilePeer::connected() const { return impl_->alive; }
void HostilePeer::Close() { impl_->Reset(); }

namespace {
bool LoadCredentials(SSL_CTX* ctx, const std::string& cert_pem, const std::string& key_pem) {
  BIO* cb = BIO_new_mem_buf(cert_pem.data(), static_cast<int>(cert_pem.size()));
  X509* cert = PEM_read_bio_X509(cb, nullptr, nullptr, nullptr);
  BIO_free(cb);
  BIO* kb = BIO_new_mem_buf(key_pem.data(), static_cast<int>(key_pem.size()));
  EVP_PKEY* key = PEM_read_bio_PrivateKey(kb, nullptr, nullptr, nullptr);
  BIO_free(kb);
  const bool ok = cert && key && SSL_CTX_use_certificate(ctx, cert) == 1 &&
                  SSL_CTX_use_PrivateKey(ctx, key) == 1;
  X509_free(cert);
  EVP_PKEY_free(key);
  return ok;
}

// A TLS 1.3 context with the peer's credentials; the server side asks for the dialer's
// certificate (the daemon sends one) and accepts whatever comes: the attacker verifies nothing.
SSL_CTX* MakeContext(bool server, const std::string& cert_pem, const std::string& key_pem) {
  SSL_CTX* ctx = SSL_CTX_new(server ? TLS_server_method() : TLS_client_method());
  SSL_CTX_set_min_proto_version(ctx, TLS1_3_VERSION);
  if (server) {
    SSL_CTX_set_verify(ctx, SSL_VERIFY_PEER, [](int, X509_STORE_CTX*) { return 1; });
  } else {
    SSL_CTX_set_verify(ctx, SSL_VERIFY_NONE, nullptr);
  }
  if (!LoadCredentials(ctx, cert_pem, key_pem)) {
    SSL_CTX_free(ctx);
    return nullptr;
  }
  return ctx;
}

void SetSocketTimeouts(int fd, std::chrono::milliseconds timeout) {
  timeval tv{static_cast<time_t>(timeout.count() / 1000),
             static_cast<suseconds_t>((timeout.count() % 1000) * 1000)};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
}
}  // namespace

// TLS handshake on the connected m.fd with `ctx` (either side), then the hellos.
Status HostilePeer::Handshake(SSL_CTX* ctx, bool server, std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  SetSocketTimeouts(m.fd, timeout);
  m.ssl = SSL_new(ctx);
  SSL_set_fd(m.ssl, m.fd);
  if ((server ? SSL_accept(m.ssl) : SSL_connect(m.ssl)) != 1) {
    ERR_clear_error();
    m.Reset();
    return Status::Unavailable("TLS handshake failed");
  }
  return Hello(timeout);
}

Status HostilePeer::Connect(std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  m.Reset();
  if (!m.ctx && !(m.ctx = MakeContext(false, o_.cert_pem, o_.key_pem))) {
    return Status::InvalidArgument("cannot load the hostile peer's certificate and key");
  }
  m.fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(o_.port);
  if (inet_pton(AF_INET, o_.host.c_str(), &a.sin_addr) != 1) {
    m.Reset();
    return Status::InvalidArgument("not an IPv4 address: " + o_.host);
  }
  SetSocketTimeouts(m.fd, timeout);
  if (::connect(m.fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    m.Reset();
    return Status::Unavailable("connect refused");
  }
  return Handshake(m.ctx, false, timeout);
}

Status HostilePeer::Hello(std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  m.alive = true;
  m.decoder = std::make_unique<FrameDecoder>();
  if (!WriteFrame(LinkFrameType::kHello, 0, 0,
                  Bytes(o_.peer_id.begin(), o_.peer_id.end()))) {
    m.Reset();
    return Status::Unavailable("link closed before our hello was written");
  }
  auto hello = WaitFor([](const LinkFrame& f) { return f.type == LinkFrameType::kHello; },
                       timeout);
  if (!hello) {
    m.Reset();
    return Status::Unavailable("no hello from the daemon (refused?)");
  }
  return Status::Ok();
}

Status HostilePeer::Accept(int listen_fd, std::chrono::milliseconds timeout) {
  Impl& m = *impl_;
  m.Reset();
  if (!m.server_ctx && !(m.server_ctx = MakeContext(true, o_.cert_pem, o_.key_pem))) {
    return Status::InvalidArgument("cannot load the hostile peer's certificate and key");
  }
  pollfd p{listen_fd, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) {
    return Status::DeadlineExceeded("no daemon dialed in");
  }
  m.fd = ::accept(listen_fd, nullptr, nullptr);
  if (m.fd < 0) return Status::Unavailable("accept failed");
  return Handshake(m.server_ctx, true, std::chrono::milliseconds(5000));
}

bool HostilePeer::Write(const Bytes& bytes) {
  Impl& m = *impl_;
  if (!m.alive) return false;
  size_t off = 0;
  while (off < bytes.size()) {
    const int n = SSL_write(m.ssl, bytes.data() + off, static_cast<int>(bytes.size() - off));
    if (n <= 0) {
      ERR_clear_error();
      m.alive = false;
      return false;
    }
    off += static_cast<size_t>(n);
  }
  last_write_ = Clock::now();
  return true;
}

bool HostilePeer::WriteFrame(LinkFrameType type, uint64_t session, uint64_t step,
                             const Bytes& payload) {
  return Write(EncodeLinkFrame(type, session, step, o_.sender, payload.data(), payload.size()));
}

// Reads one chunk if one arrives within `timeout_ms` (0: only what is there). False once the
// link is gone.
bool HostilePeer::ReadSome(int timeout_ms) {
  Impl& m = *impl_;
  if (!m.alive) return false;
  if (SSL_pending(m.ssl) == 0) {
    pollfd p{m.fd, POLLIN, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r <= 0) return true;  // nothing yet
  }
  std::array<uint8_t, 16384> buf;
  const int n = SSL_read(m.ssl, buf.data(), static_cast<int>(buf.size()));
  if (n <= 0) {
    const int e = SSL_get_error(m.ssl, n);
    ERR_clear_error();
    if (e == SSL_ERROR_WANT_READ || e == SSL_ERROR_WANT_WRITE) return true;
    m.alive = false;
    return false;
  }
  if (!m.decoder->Feed(buf.data(), static_cast<size_t>(n)).ok()) {
    m.alive = false;
    return false;
  }
  while (auto f = m.decoder->Next()) {
    ++frames_received_;
    if (m.in.size() < 4096) m.in.push_back(std::move(*f));
  }
  return true;
}

bool HostilePeer::Drain() {
  for (int i = 0; i < 64; ++i) {
    if (!ReadSome(0)) return false;
    pollfd p{impl_->fd, POLLIN, 0};
    if (SSL_pending(impl_->ssl) == 0 && ::poll(&p, 1, 0) <= 0) break;
  }
  impl_->in.clear();
  return impl_->alive;
}

std::optional<LinkFrame> HostilePeer::WaitFor(const std::function<bool(const LinkFrame&)>& match,
                                              std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (true) {
    while (!impl_->in.empty()) {
      LinkFrame f = std::move(impl_->in.front());
      impl_->in.pop_front();
      if (match(f)) return f;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now());
    if (left.count() <= 0 || !impl_->alive) return std::nullopt;
    // Stay alive while waiting: the daemon closes a link silent for its dead-after deadline.
    if (Clock::now() - last_write_ > std::chrono::milliseconds(500)) {
      (void)WriteFrame(LinkFrameType::kHeartbeat, 0, 0, {});
    }
    if (!ReadSome(static_cast<int>(std::min<int64_t>(left.count(), 100)))) {
      if (impl_->in.empty()) return std::nullopt;
    }
  }
}

bool HostilePeer::WaitClosed(std::chrono::milliseconds timeout) {
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until) {
    if (!ReadSome(100)) return true;
    impl_->in.clear();
  }
  return false;
}

Bytes RandomFrame(std::mt19937_64& rng, uint32_t sender, int parties, int malformed_percent) {
  auto pick = [&](uint64_t n) { return std::uniform_int_distribution<uint64_t>(0, n - 1)(rng); };
  // Fields that hit the bounds: small values, values just inside and outside the windows, the
  // reserved steps, and anything at all.
  auto field64 = [&]() -> uint64_t {
    switch (pick(8)) {
      case 0: return 0;
      case 1: return 1 + pick(4);
      case 2: return (uint64_t{1} << 20) + pick(3) - 1;
      case 3: return (uint64_t{1} << 63) + pick(4);
      case 4: return ~uint64_t{0} - 0xff;
      case 5: return ~uint64_t{0} - pick(2);
      case 6: return pick(4096);
      default: return rng();
    }
  };
  auto index32 = [&]() -> uint32_t {
    switch (pick(5)) {
      case 0: return static_cast<uint32_t>(pick(static_cast<uint64_t>(parties)));
      case 1: return 0xffffffffu;  // -1
      case 2: return static_cast<uint32_t>(parties + pick(3));
      case 3: return 0x7fffffffu;
      default: return static_cast<uint32_t>(rng());
    }
  };
  const auto type = static_cast<LinkFrameType>(1 + pick(6));
  uint64_t session = pick(3) == 0 ? 1 + pick(2) : field64();
  uint64_t step = field64();
  Bytes payload;
  switch (type) {
    case LinkFrameType::kAbort: {
      step = 0;
      AbortInfo info{session, field64(), static_cast<int>(index32()),
                     static_cast<StatusCode>(pick(12)), static_cast<int>(index32())};
      payload = EncodeAbort(info);
      if (pick(8) == 0) payload.resize(pick(32));
      break;
    }
    case LinkFrameType::kHeartbeat:
      if (pick(16) == 0) payload.resize(1 + pick(8));
      break;
    case LinkFrameType::kControl: {
      session = step = pick(16) == 0 ? 1 : 0;
      payload.resize(pick(200));
      for (auto& b : payload) b = static_cast<uint8_t>(rng());
      if (!payload.empty()) payload[0] = static_cast<uint8_t>(pick(5));
      break;
    }
    case LinkFrameType::kHello:
      payload = Bytes{'r', 'o', 'b', 'o', 't'};
      break;
    default: {
      const uint64_t elements = pick(4) == 0 ? pick(1000) : pick(4);
      payload.resize(pick(4) == 0 ? pick(64) : 4 + elements * 16);
      for (auto& b : payload) b = static_cast<uint8_t>(rng());
      for (size_t i = 0; i < 4 && i < payload.size(); ++i) {
        payload[i] = static_cast<uint8_t>(elements >> (8 * i));
      }
    }
  }
  Bytes f = EncodeLinkFrame(type, session, step, sender, payload.data(), payload.size());
  if (static_cast<int>(pick(100)) < malformed_percent) {
    switch (pick(5)) {
      case 0: f[4] = static_cast<uint8_t>(rng()); break;            // version
      case 1: f[5] = static_cast<uint8_t>(7 + pick(249)); break;    // type
      case 2: f[6] = static_cast<uint8_t>(1 + pick(255)); break;    // reserved
      case 3: f[24] ^= static_cast<uint8_t>(1 + pick(255)); break;  // sender
      default: {                                                     // length
        const uint32_t len = pick(2) ? static_cast<uint32_t>(pick(24))
                                     : static_cast<uint32_t>(rng() | 0x10000000u);
        for (int i = 0; i < 4; ++i) f[i] = static_cast<uint8_t>(len >> (8 * i));
      }
    }
  }
  return f;
}

}  // namespace privauction::testkit
