// PeerLink: one mutually authenticated TLS 1.3 connection to one peer of the mesh.
//
// Life of a link: TCP connected (dialed or accepted) -> TLS handshake within the handshake
// deadline -> the certificate must name the expected peer (dialer side) or some peer that is
// expected to dial us (acceptor side) -> both sides send a hello frame carrying their peer id,
// which must match the certificate -> up. While up, frames are checked against the protocol
// (sender index, heartbeat shape, no second hello), heartbeats are sent every interval and the
// link is declared dead when nothing at all arrives within the dead-after deadline. Heartbeats
// carry the sender's progress (the session and step its party is at, LinkOwner::LocalProgress)
// and are passed to the owner like any other frame. Bytes already waiting in this end's socket
// or TLS buffers count as arrived: a peer is not declared dead because this process was too
// busy to read it. Any failure closes the link once, with one reason, reported to the owner.
//
// Threading: every handler runs on the link's strand. TrySend may be called from any thread;
// it never blocks. One async_write is in flight at a time; the queue is bounded in bytes.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <deque>
#include <memory>
#include <string>
#include <utility>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl/stream.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>

#include "privauctiond/net/frame_codec.h"

namespace privauctiond::net {

struct LinkTiming {
  std::chrono::milliseconds handshake_timeout{5000};
  std::chrono::milliseconds heartbeat_interval{1000};
  // A link on which nothing at all arrives for this long is closed (its peer is presumed dead:
  // killed, stopped, hung or cut off). The io thread sends heartbeats while the party computes.
  std::chrono::milliseconds dead_after{10000};
  size_t max_frame_bytes = kDefaultMaxFrameBytes;
  size_t max_queue_bytes = size_t{256} << 20;
};

class PeerLink;

// What a link needs from the mesh that owns it. Called on the link's strand.
class LinkOwner {
 public:
  virtual ~LinkOwner() = default;
  // Acceptor side: the index of the peer this certificate identifies and that is expected to
  // dial us, or -1 with `reason` set.
  virtual int IdentifyAcceptedPeer(X509* cert, std::string* reason) = 0;
  // Dialer side: true when this certificate identifies exactly the peer `expected` (it names
  // no other peer of the fleet, this one included); else false with `reason` set.
  virtual bool CheckDialedPeer(X509* cert, int expected, std::string* reason) = 0;
  virtual const std::string& PeerId(int index) const = 0;
  // (session, step) this party is at, for the heartbeats; (0, 0) between sessions. Any thread.
  virtual std::pair<uint64_t, uint64_t> LocalProgress() const = 0;
  virtual void LinkUp(const std::shared_ptr<PeerLink>& link) = 0;
  virtual void LinkFrameIn(const std::shared_ptr<PeerLink>& link, LinkFrame frame) = 0;
  // Called once per link that was started, whether or not it ever came up.
  virtual void LinkDown(const std::shared_ptr<PeerLink>& link, const std::string& reason) = 0;
};

class PeerLink : public std::enable_shared_from_this<PeerLink> {
 public:
  using Stream = boost::asio::ssl::stream<boost::asio::ip::tcp::socket>;
  enum class Role { kDialer, kAcceptor };

  // `expected_peer` is the peer index for a dialer, -1 for an acceptor (found from the cert).
  PeerLink(boost::asio::ip::tcp::socket socket, boost::asio::ssl::context& ctx, Role role,
           int self_index, const std::string& self_id, int expected_peer,
           const LinkTiming& timing, std::shared_ptr<LinkOwner> owner);

  // Begins the handshake. Call once.
  void Start();
  // Queues an encoded link frame. False (nothing queued) when the link is not up or the queue
  // would exceed its bound. Any thread.
  bool TrySend(std::shared_ptr<const Bytes> frame);
  // Closes the link with `reason` (logged by the owner). Any thread; idempotent.
  void Close(const std::string& reason);

  int peer() const { return peer_; }
  Role role() const { return role_; }
  const std::string& remote_address() const { return remote_; }
  double handshake_ms() const { return handshake_ms_; }
  uint64_t bytes_sent() const { return bytes_sent_.load(); }
  uint64_t bytes_received() const { return bytes_received_.load(); }
  bool up() const { return up_.load(); }
  // True once the peer's certificate is verified and names it (peer() is set then; the hello
  // exchange may still be under way). Any thread.
  bool authenticated() const { return authenticated_.load(std::memory_order_acquire); }
  // True once the hello exchange completed (stays true after close).
  bool ever_up() const { return ever_up_.load(); }

 private:
  void OnHandshake(const boost::system::error_code& ec);
  void OnFrame(LinkFrame frame);
  void ReadMore();
  void WriteNext();
  void ArmHeartbeat();
  void ArmLiveness();
  // Bytes from the peer that have arrived but not been read (socket or TLS record buffer).
  bool BytesWaiting();
  void CloseOnStrand(const std::string& reason);
  void Enqueue(std::shared_ptr<const Bytes> frame);

  Stream stream_;
  boost::asio::strand<boost::asio::any_io_executor> strand_;
  Role role_;
  int self_index_;
  std::string self_id_;
  int peer_;  // -1 until identified
  LinkTiming timing_;
  std::shared_ptr<LinkOwner> owner_;
  std::string remote_;

  boost::asio::steady_timer handshake_timer_;
  boost::asio::steady_timer heartbeat_timer_;
  boost::asio::steady_timer liveness_timer_;
  std::chrono::steady_clock::time_point started_;
  std::chrono::steady_clock::time_point last_read_;
  double handshake_ms_ = 0;

  FrameDecoder decoder_;
  std::array<uint8_t, 64 * 1024> read_buffer_;
  std::deque<std::shared_ptr<const Bytes>> queue_;
  bool writing_ = false;
  bool hello_received_ = false;
  bool closed_ = false;  // strand only
  std::atomic<bool> authenticated_{false};
  std::atomic<bool> up_{false};
  std::atomic<bool> ever_up_{false};
  std::atomic<bool> closing_{false};
  std::atomic<size_t> queued_bytes_{0};
  std::atomic<uint64_t> bytes_sent_{0};
  std::atomic<uint64_t> bytes_received_{0};
};

}  // namespace privauctiond::net
