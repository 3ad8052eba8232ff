#include "privauctiond/net/peer_link.h"

#include <boost/asio/bind_executor.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl/error.hpp>
#include <boost/asio/write.hpp>
#include <openssl/ssl.h>
#include <openssl/x509.h>

#include "privauction/random.h"
#include "privauctiond/net/tls_identity.h"

namespace privauctiond::net {

namespace asio = boost::asio;
using boost::system::error_code;

namespace {

std::string Describe(const error_code& ec) {
  if (ec == asio::error::eof) return "peer closed the connection";
  if (ec == asio::ssl::error::stream_truncated) return "peer closed the connection (TLS stream truncated)";
  return ec.message();
}

}  // namespace

PeerLink::PeerLink(asio::ip::tcp::socket socket, asio::ssl::context& ctx, Role role,
                   int self_index, const std::string& self_id, int expected_peer,
                   const LinkTiming& timing, std::shared_ptr<LinkOwner> owner)
    : stream_(std::move(socket), ctx),
      strand_(asio::make_strand(stream_.get_executor())),
      role_(role),
      self_index_(self_index),
      self_id_(self_id),
      peer_(expected_peer),
      timing_(timing),
      owner_(std::move(owner)),
      handshake_timer_(strand_),
      heartbeat_timer_(strand_),
      liveness_timer_(strand_),
      decoder_(timing.max_frame_bytes) {
  error_code ec;
  const auto ep = stream_.lowest_layer().remote_endpoint(ec);
  remote_ = ec ? std::string("unknown address") : ep.address().to_string() + ":" + std::to_string(ep.port());
}

void PeerLink::Start() {
  asio::post(strand_, [self = shared_from_this()] {
    self->started_ = std::chrono::steady_clock::now();
    self->last_read_ = self->started_;
    self->handshake_timer_.expires_after(self->timing_.handshake_timeout);
    self->handshake_timer_.async_wait([self](const error_code& ec) {
      if (ec || self->closed_ || self->hello_received_) return;
      self->CloseOnStrand("TLS handshake and hello not finished within " +
                          std::to_string(self->timing_.handshake_timeout.count()) + " ms");
    });
    const auto type = self->role_ == Role::kDialer ? asio::ssl::stream_base::client
                                                   : asio::ssl::stream_base::server;
    self->stream_.async_handshake(
        type, asio::bind_executor(self->strand_,
                                  [self](const error_code& ec) { self->OnHandshake(ec); }));
  });
}

void PeerLink::OnHandshake(const error_code& ec) {
  if (closed_) return;
  SSL* ssl = stream_.native_handle();
  if (ec) {
    std::string why = "TLS handshake failed: " + Describe(ec);
    const long verify = SSL_get_verify_result(ssl);
    if (verify != X509_V_OK) {
      why += std::string(" (certificate: ") + X509_verify_cert_error_string(verify) + ")";
    }
    CloseOnStrand(why);
    return;
  }
  X509* cert = SSL_get0_peer_certificate(ssl);
  if (cert == nullptr) {
    CloseOnStrand("peer presented no certificate");
    return;
  }
  if (role_ == Role::kDialer) {
    std::string reason;
    if (!owner_->CheckDialedPeer(cert, peer_, &reason)) {
      CloseOnStrand(reason);
      return;
    }
  } else {
    std::string reason;
    peer_ = owner_->IdentifyAcceptedPeer(cert, &reason);
    if (peer_ < 0) {
      CloseOnStrand(reason);
      return;
    }
  }
  handshake_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                            started_).count();
  // Before the hello goes out: once the peer can see this link up, the mesh must not take it
  // for an unauthenticated connection (MeshOptions::max_pending_per_address).
  authenticated_.store(true, std::memory_order_release);
  Bytes hello = EncodeLinkFrame(LinkFrameType::kHello, 0, 0, static_cast<uint32_t>(self_index_),
                                reinterpret_cast<const uint8_t*>(self_id_.data()),
                                self_id_.size());
  Enqueue(std::make_shared<const Bytes>(std::move(hello)));
  ArmLiveness();
  ReadMore();
}

void PeerLink::ReadMore() {
  stream_.async_read_some(
      asio::buffer(read_buffer_),
      asio::bind_executor(strand_, [self = shared_from_this()](const error_code& ec, size_t n) {
        if (self->closed_) return;
        if (ec) {
          self->CloseOnStrand(Describe(ec));
          return;
        }
        self->bytes_received_ += n;
        self->last_read_ = std::chrono::steady_clock::now();
        const privauction::Status s = self->decoder_.Feed(self->read_buffer_.data(), n);
        privauction::SecureWipe(self->read_buffer_.data(), n);  // frames may carry keys
        while (auto frame = self->decoder_.Next()) {
          self->OnFrame(std::move(*frame));
          if (self->closed_) return;
        }
        if (!s.ok()) {
          self->CloseOnStrand("malformed frame: " + s.message());
          return;
        }
        self->ReadMore();
      }));
}

void PeerLink::OnFrame(LinkFrame frame) {
  const std::string& peer_id = owner_->PeerId(peer_);
  if (frame.sender != static_cast<uint32_t>(peer_)) {
    CloseOnStrand("out of protocol: " + std::string(LinkFrameTypeName(frame.type)) +
                  " frame claims sender " + std::to_string(frame.sender) + ", this link is party " +
                  std::to_string(peer_));
    return;
  }
  if (!hello_received_) {
    if (frame.type != LinkFrameType::kHello) {
      CloseOnStrand("out of protocol: " + std::string(LinkFrameTypeName(frame.type)) +
                    " frame before hello");
      return;
    }
    const std::string claimed(frame.payload.begin(), frame.payload.end());
    if (claimed != peer_id || frame.session != 0 || frame.step != 0) {
      CloseOnStrand("out of protocol: hello does not match the certificate's peer id '" +
                    peer_id + "'");
      return;
    }
    hello_received_ = true;
    handshake_timer_.cancel();
    up_ = true;
    ever_up_ = true;
    owner_->LinkUp(shared_from_this());
    ArmHeartbeat();
    return;
  }
  switch (frame.type) {
    case LinkFrameType::kHello:
      CloseOnStrand("out of protocol: second hello");
      return;
    case LinkFrameType::kHeartbeat:
      if (!frame.payload.empty()) {
        CloseOnStrand("out of protocol: heartbeat with a payload");
        return;
      }
      owner_->LinkFrameIn(shared_from_this(), std::move(frame));
      return;
    case LinkFrameType::kControl:
      if (frame.session != 0 || frame.step != 0) {
        CloseOnStrand("out of protocol: control frame with a session or step");
        return;
      }
      owner_->LinkFrameIn(shared_from_this(), std::move(frame));
      return;
    default:
      owner_->LinkFrameIn(shared_from_this(), std::move(frame));
  }
}

void PeerLink::ArmHeartbeat() {
  heartbeat_timer_.expires_after(timing_.heartbeat_interval);
  heartbeat_timer_.async_wait([self = shared_from_this()](const error_code& ec) {
    if (ec || self->closed_) return;
    if (!self->writing_) {
      const auto [session, step] = self->owner_->LocalProgress();
      Bytes hb = EncodeLinkFrame(LinkFrameType::kHeartbeat, session, step,
                                 static_cast<uint32_t>(self->self_index_), nullptr, 0);
      self->Enqueue(std::make_shared<const Bytes>(std::move(hb)));
    }
    self->ArmHeartbeat();
  });
}

void PeerLink::ArmLiveness() {
  liveness_timer_.expires_at(last_read_ + timing_.dead_after);
  liveness_timer_.async_wait([self = shared_from_this()](const error_code& ec) {
    if (ec || self->closed_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - self->last_read_ >= self->timing_.dead_after && self->BytesWaiting()) {
      // The peer did send: this process was too busy to read it yet. Look again shortly.
      self->liveness_timer_.expires_at(now + std::min(self->timing_.dead_after,
                                                      std::chrono::milliseconds(500)));
      self->liveness_timer_.async_wait([self](const error_code& e) {
        if (e || self->closed_) return;
        self->ArmLiveness();
      });
      return;
    }
    if (now - self->last_read_ >= self->timing_.dead_after) {
      self->CloseOnStrand("no data for " + std::to_string(self->timing_.dead_after.count()) +
                          " ms (dead-link deadline)");
      return;
    }
    self->ArmLiveness();
  });
}

bool PeerLink::BytesWaiting() {
  error_code ec;
  const size_t in_socket = stream_.lowest_layer().available(ec);
  if (!ec && in_socket > 0) return true;
  return SSL_pending(stream_.native_handle()) > 0;
}

bool PeerLink::TrySend(std::shared_ptr<const Bytes> frame) {
  if (!up_.load() || closing_.load()) return false;
  const size_t size = frame->size();
  const size_t before = queued_bytes_.fetch_add(size);
  if (before + size > timing_.max_queue_bytes) {
    queued_bytes_.fetch_sub(size);
    return false;
  }
  asio::post(strand_, [self = shared_from_this(), frame = std::move(frame)]() mutable {
    if (self->closed_) return;
    self->queue_.push_back(std::move(frame));
    if (!self->writing_) self->WriteNext();
  });
  return true;
}

void PeerLink::Enqueue(std::shared_ptr<const Bytes> frame) {
  queued_bytes_ += frame->size();
  queue_.push_back(std::move(frame));
  if (!writing_) WriteNext();
}

void PeerLink::WriteNext() {
  if (queue_.empty() || closed_) {
    writing_ = false;
    return;
  }
  writing_ = true;
  std::shared_ptr<const Bytes> frame = queue_.front();
  asio::async_write(
      stream_, asio::buffer(*frame),
      asio::bind_executor(strand_, [self = shared_from_this(), frame](const error_code& ec,
                                                                      size_t n) {
        self->queued_bytes_ -= frame->size();
        if (self->closed_) return;
        self->queue_.pop_front();
        if (ec) {
          self->CloseOnStrand("write failed: " + Describe(ec));
          return;
        }
        self->bytes_sent_ += n;
        self->WriteNext();
      }));
}

void PeerLink::Close(const std::string& reason) {
  closing_ = true;
  asio::post(strand_, [self = shared_from_this(), reason] { self->CloseOnStrand(reason); });
}

void PeerLink::CloseOnStrand(const std::string& reason) {
  if (closed_) return;
  closed_ = true;
  closing_ = true;
  up_ = false;
  handshake_timer_.cancel();
  heartbeat_timer_.cancel();
  liveness_timer_.cancel();
  error_code ignored;
  stream_.lowest_layer().shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
  stream_.lowest_layer().close(ignored);
  queue_.clear();
  writing_ = false;
  owner_->LinkDown(shared_from_this(), reason);
}

}  // namespace privauctiond::net
