// HostilePeer: an authenticated fleet peer that a test scripts frame by frame (issue 23: a peer
// that turns hostile). It holds one fleet peer's real key and certificate, connects over TLS
// 1.3 to a daemon's peer port, exchanges hellos as that peer, and then writes whatever bytes the
// test gives it: well-formed frames with out-of-range or inconsistent fields, floods, garbage.
// It reads what the daemon sends (so that its heartbeats and control frames can be answered or
// copied) and notices when the daemon closes the link.
//
// For tests and test tools only (testkit; nothing installed links it). Blocking I/O on the
// calling thread; one HostilePeer per thread. It verifies nothing about the daemon's
// certificate: it is the attacker, not the victim.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include "privauction/status.h"
#include "privauctiond/net/frame_codec.h"

struct ssl_ctx_st;  // OpenSSL's SSL_CTX

namespace privauction::testkit {

class HostilePeer {
 public:
  struct Options {
    std::string cert_pem, key_pem;
    std::string peer_id;   // the id its certificate names
    uint32_t sender = 0;   // its party index (position in the fleet's sorted ids)
    std::string host = "127.0.0.1";
    uint16_t port = 0;
  };
  explicit HostilePeer(Options o);
  ~HostilePeer();

  // TCP connect, TLS handshake, our hello, and the daemon's hello within `timeout`. Error
  // (Unavailable) when refused or closed first.
  Status Connect(std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));
  // The same as the acceptor: accepts one connection on `listen_fd` (a listening TCP socket
  // on the real peer's port, which the daemons dial), TLS handshake as the server, hellos.
  Status Accept(int listen_fd, std::chrono::milliseconds timeout = std::chrono::milliseconds(30000));
  void Close();
  bool connected() const;

  // Writes raw bytes; false once the link is gone (the daemon closed it).
  bool Write(const Bytes& bytes);
  bool WriteFrame(privauctiond::net::LinkFrameType type, uint64_t session, uint64_t step,
                  const Bytes& payload);
  // Reads whatever has arrived (without waiting); false once the link is gone.
  bool Drain();
  // Waits up to `timeout` for a frame from the daemon that `match` accepts (frames before it
  // are consumed). nullopt on timeout or a closed link.
  std::optional<privauctiond::net::LinkFrame> WaitFor(
      const std::function<bool(const privauctiond::net::LinkFrame&)>& match,
      std::chrono::milliseconds timeout);
  // Waits up to `timeout` for the daemon to close the link (reading and discarding).
  bool WaitClosed(std::chrono::milliseconds timeout);

  uint64_t frames_received() const { return frames_received_; }

 private:
  bool ReadSome(int timeout_ms);
  Status Hello(std::chrono::milliseconds timeout);
  Status Handshake(::ssl_ctx_st* ctx, bool server, std::chrono::milliseconds timeout);
  struct Impl;
  Options o_;
  std::unique_ptr<Impl> impl_;
  uint64_t frames_received_ = 0;
  std::chrono::steady_clock::time_point last_write_{};
};

// Frame generators: link frames (length prefix included) from `sender`.
//   RandomFrame: any type, fields drawn to hit bounds (ranges, steps near the window, sessions
//   few or many, payloads empty, short, long, garbage), about `malformed_percent` of them
//   malformed at the link level (bad length, version, type, reserved bits, wrong sender).
Bytes RandomFrame(std::mt19937_64& rng, uint32_t sender, int parties, int malformed_percent);

}  // namespace privauction::testkit
