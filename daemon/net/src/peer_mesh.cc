#include "privauctiond/net/peer_mesh.h"

#include <algorithm>
#include <map>
#include <random>
#include <set>

#include <boost/asio/bind_executor.hpp>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <openssl/rand.h>

#include "privauctiond/net/refusal_log.h"
#include "privauctiond/net/tls_identity.h"

namespace privauctiond::net {

namespace asio = boost::asio;
using asio::ip::tcp;
using boost::system::error_code;
using privauction::Result;
using privauction::Status;
using Clock = std::chrono::steady_clock;

class PeerMesh::Impl final : public LinkOwner, public std::enable_shared_from_this<Impl> {
 public:
  struct PeerState {
    PeerAddress address;
    bool we_dial = false;
    bool linked = true;
    std::shared_ptr<PeerLink> link;  // the current up link
    int attempt = 0;
    std::unique_ptr<asio::steady_timer> retry_timer;
    LinkInfo info;
  };

  Impl(asio::io_context& io, MeshOptions options, std::shared_ptr<asio::ssl::context> tls,
       std::shared_ptr<spdlog::logger> log, std::vector<std::string> fleet, int self_index)
      : io_(io),
        strand_(asio::make_strand(io)),
        options_(std::move(options)),
        tls_(std::move(tls)),
        log_(std::move(log)),
        fleet_(std::move(fleet)),
        self_index_(self_index),
        acceptor_(strand_),
        refusals_(options_.refusal_log_interval, options_.refusal_log_addresses, log_),
        refusal_timer_(strand_),
        peers_(fleet_.size()) {
    uint64_t seed = 0;
    if (RAND_bytes(reinterpret_cast<unsigned char*>(&seed), sizeof(seed)) != 1) seed = 1;
    jitter_.seed(seed);
    for (size_t p = 0; p < fleet_.size(); ++p) {
      if (static_cast<int>(p) == self_index_) continue;
      PeerState& st = peers_[p];
      st.info.peer_id = fleet_[p];
      st.linked = std::find(options_.unlinked.begin(), options_.unlinked.end(), fleet_[p]) ==
                  options_.unlinked.end();
      st.we_dial = st.linked && self_index_ < static_cast<int>(p);
      st.info.we_dial = st.we_dial;
      st.info.linked = st.linked;
      st.retry_timer = std::make_unique<asio::steady_timer>(strand_);
      for (const auto& a : options_.peers) {
        if (a.id == fleet_[p]) st.address = a;
      }
    }
  }

  // ---- LinkOwner (called on link strands) ----
  // The one fleet peer (possibly this one) that `cert` names, or -1 with `reason` set.
  int NamedPeer(X509* cert, std::string* reason) const {
    const std::vector<int> named = FleetPeersNamed(cert, fleet_);
    if (named.size() == 1) return named[0];
    *reason = std::string(named.empty() ? "certificate names no peer of this fleet"
                                        : "certificate names more than one peer of this fleet") +
              " (its DNS names: " + DescribeDnsNames(cert) + ")";
    return -1;
  }

  int IdentifyAcceptedPeer(X509* cert, std::string* reason) override {
    const int p = NamedPeer(cert, reason);
    if (p < 0) return -1;
    if (p == self_index_) {
      *reason = "certificate names this peer itself ('" + fleet_[p] + "')";
      return -1;
    }
    if (!peers_[p].linked) {
      *reason = "peer '" + fleet_[p] + "' dialed us, but this peer ('" + fleet_[self_index_] +
                "') keeps no link with it (committee mode: clients link to the committee only)";
      return -1;
    }
    if (peers_[p].we_dial) {
      *reason = "peer '" + fleet_[p] + "' dialed us, but by the dialing rule this peer ('" +
                fleet_[self_index_] + "') dials it";
      return -1;
    }
    return p;
  }

  bool CheckDialedPeer(X509* cert, int expected, std::string* reason) override {
    const std::vector<int> named = FleetPeersNamed(cert, fleet_);
    if (named.size() == 1 && named[0] == expected) return true;
    const bool names_expected = std::find(named.begin(), named.end(), expected) != named.end();
    *reason = names_expected
                  ? "certificate names more than one peer of this fleet (its DNS names: " +
                        DescribeDnsNames(cert) + ")"
                  : "certificate does not name the expected peer '" + PeerId(expected) +
                        "' (its DNS names: " + DescribeDnsNames(cert) + ")";
    return false;
  }

  const std::string& PeerId(int index) const override {
    static const std::string kUnknown = "unidentified";
    return index >= 0 && index < static_cast<int>(fleet_.size()) ? fleet_[index] : kUnknown;
  }

  std::pair<uint64_t, uint64_t> LocalProgress() const override {
    std::lock_guard<std::mutex> lock(progress_mu_);
    return progress_;
  }
  void SetLocalProgress(uint64_t session, uint64_t step) {
    std::lock_guard<std::mutex> lock(progress_mu_);
    progress_ = {session, step};
  }

  void LinkUp(const std::shared_ptr<PeerLink>& link) override {
    asio::post(strand_, [self = shared_from_this(), link] { self->OnLinkUp(link); });
  }

  void LinkFrameIn(const std::shared_ptr<PeerLink>& link, LinkFrame frame) override {
    MeshListener* l = listener_.load();
    if (l != nullptr) l->OnMeshFrame(link->peer(), std::move(frame));
  }

  void LinkDown(const std::shared_ptr<PeerLink>& link, const std::string& reason) override {
    asio::post(strand_, [self = shared_from_this(), link, reason] { self->OnLinkDown(link, reason); });
  }

  // ---- mesh strand ----
  void ForgetHandshake(const std::shared_ptr<PeerLink>& link) {
    pending_.erase(link.get());
    auto it = awaiting_hello_.find(link->peer());
    if (it != awaiting_hello_.end() && it->second.link.lock() == link) awaiting_hello_.erase(it);
  }

  void OnLinkUp(const std::shared_ptr<PeerLink>& link) {
    ForgetHandshake(link);
    const int p = link->peer();
    if (stopping_) {
      link->Close("mesh stopping");
      return;
    }
    std::shared_ptr<PeerLink> old;
    {
      std::lock_guard<std::mutex> lock(mu_);
      PeerState& st = peers_[p];
      old = st.link;
      st.link = link;
      st.attempt = 0;
      st.info.handshake_ms = link->handshake_ms();
      ++st.info.links_established;
    }
    if (old) old->Close("replaced by a newer connection from the same peer");
    if (MeshListener* l = listener_.load()) l->OnLinkState(p, true);
    {
      // Up for IsUp, WaitAllUp and Links only once the listener knows: a caller that waited
      // for the link and then receives through the listener's transport finds it up there too.
      std::lock_guard<std::mutex> lock(mu_);
      if (peers_[p].link == link) {
        peers_[p].info.up = true;
        peers_[p].info.last_error.clear();  // an error from before this link is not its own
      }
    }
    log_->info("peer {}: link up ({} {}, TLS handshake {:.1f} ms)", fleet_[p],
               link->role() == PeerLink::Role::kDialer ? "dialed" : "accepted from",
               link->remote_address(), link->handshake_ms());
    cv_.notify_all();
  }

  void OnLinkDown(const std::shared_ptr<PeerLink>& link, const std::string& reason) {
    ForgetHandshake(link);
    std::string source;  // an accepted link's source address
    if (auto it = all_.find(link.get()); it != all_.end()) {
      source = std::move(it->second.source);
      all_.erase(it);
    }
    const int p = link->peer();
    bool was_current = false;
    if (p >= 0) {
      std::lock_guard<std::mutex> lock(mu_);
      PeerState& st = peers_[p];
      if (st.link == link) {
        st.link.reset();
        st.info.up = false;
        was_current = true;
      }
      st.info.last_error = reason;
    }
    if (was_current) {
      if (MeshListener* l = listener_.load()) l->OnLinkState(p, false);
      if (stopping_) {
        log_->info("peer {}: link closed ({})", fleet_[p], reason);
      } else {
        log_->warn("peer {}: link down: {}", fleet_[p], reason);
      }
      cv_.notify_all();
    } else if (link->ever_up()) {
      log_->info("peer {}: previous link closed ({})", PeerId(p), reason);
    } else if (link->role() == PeerLink::Role::kAcceptor) {
      refusals_.Refused(source.empty() ? link->remote_address() : source,
                        link->remote_address(), reason, Clock::now());
      ArmRefusalTimer();
    } else if (!stopping_) {
      log_->warn("peer {}: link to {} failed: {}", fleet_[p], link->remote_address(), reason);
    }
    if (link->role() == PeerLink::Role::kDialer && p >= 0 && !stopping_) ScheduleDial(p);
  }

  Status Listen() {
    error_code ec;
    const auto address = asio::ip::make_address(options_.listen_host, ec);
    if (ec) return Status::InvalidArgument("listen address '" + options_.listen_host +
                                           "' is not an IP address");
    const tcp::endpoint ep(address, options_.listen_port);
    const std::string where = options_.listen_host + ":" + std::to_string(options_.listen_port);
    acceptor_.open(ep.protocol(), ec);
    if (!ec) acceptor_.set_option(asio::socket_base::reuse_address(true), ec);
    if (!ec) acceptor_.bind(ep, ec);
    if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
    if (ec) {
      error_code ignored;
      acceptor_.close(ignored);
      return Status::Unavailable("cannot listen for peers on " + where + ": " + ec.message());
    }
    listen_port_ = acceptor_.local_endpoint(ec).port();
    log_->info("listening for peers on {}:{}", options_.listen_host, listen_port_.load());
    asio::post(strand_, [self = shared_from_this()] { self->Accept(); });
    return Status::Ok();
  }

  void Accept() {
    acceptor_.async_accept(
        asio::make_strand(io_), [self = shared_from_this()](const error_code& ec, tcp::socket s) {
          if (self->stopping_ || ec == asio::error::operation_aborted) return;
          if (ec) {
            self->log_->warn("accepting a peer connection failed: {}", ec.message());
          } else {
            error_code ignored;
            const auto remote = s.remote_endpoint(ignored);
            const std::string address = remote.address().to_string();
            self->MakeRoomForHandshake(address);
            s.set_option(tcp::no_delay(true), ignored);
            auto link = std::make_shared<PeerLink>(std::move(s), *self->tls_,
                                                   PeerLink::Role::kAcceptor, self->self_index_,
                                                   self->fleet_[self->self_index_], -1,
                                                   self->options_.timing, self);
            self->pending_[link.get()] = Pending{address, ++self->pending_serial_, link};
            self->all_[link.get()] = Started{link, address};
            link->Start();
          }
          self->Accept();
        });
  }

  // Closes the oldest pending handshake from `address` when that address has used its slots,
  // then the oldest of all when every slot is taken (mesh strand). Only unauthenticated
  // connections hold slots: one whose certificate is verified may already be up on its
  // dialer's side (its hello is out), and closing it would cut a link the peer counts on.
  void MakeRoomForHandshake(const std::string& address) {
    ReleaseAuthenticatedHandshakes();
    auto evict_oldest = [&](bool same_address, const char* why) {
      auto oldest = pending_.end();
      for (auto it = pending_.begin(); it != pending_.end(); ++it) {
        if (same_address && it->second.address != address) continue;
        if (oldest == pending_.end() || it->second.serial < oldest->second.serial) oldest = it;
      }
      if (oldest == pending_.end()) return;
      std::shared_ptr<PeerLink> victim = oldest->second.link.lock();
      pending_.erase(oldest);
      if (victim) victim->Close(why);
    };
    int from_address = 0;
    for (const auto& [ptr, p] : pending_) from_address += p.address == address;
    if (from_address >= std::max(1, options_.max_pending_per_address)) {
      log_->debug("connection from {}: {} handshakes pending from that address, closing its oldest",
                  address, from_address);
      evict_oldest(true, "handshake slot taken by a newer connection from the same address");
    }
    if (static_cast<int>(pending_.size()) >= std::max(1, options_.max_pending_handshakes)) {
      // Debug only: the connection closed is refused, and so counted in the refusal log.
      log_->debug("connection from {}: {} handshakes pending, closing the oldest", address,
                  pending_.size());
      evict_oldest(false, "handshake slot taken by a newer connection");
    }
  }

  // Moves the pending connections whose certificate is verified out of the handshake slots
  // (mesh strand). They wait for their hello, under the handshake deadline, at most one per
  // peer: a newer one from the same peer closes the older, so an authenticated peer that
  // opens connections and never says hello holds one at a time.
  void ReleaseAuthenticatedHandshakes() {
    for (auto it = pending_.begin(); it != pending_.end();) {
      std::shared_ptr<PeerLink> link = it->second.link.lock();
      if (link == nullptr) {
        it = pending_.erase(it);
        continue;
      }
      if (!link->authenticated()) {
        ++it;
        continue;
      }
      const int p = link->peer();
      auto [held, fresh] = awaiting_hello_.try_emplace(p, link, it->second.serial);
      if (!fresh) {
        std::shared_ptr<PeerLink> older = held->second.link.lock();
        if (older != nullptr && held->second.serial > it->second.serial) {
          link->Close("replaced by a newer connection from the same peer");
        } else {
          held->second = AwaitingHello{link, it->second.serial};
          if (older != nullptr) older->Close("replaced by a newer connection from the same peer");
        }
      }
      it = pending_.erase(it);
    }
  }

  void StartDialing() {
    asio::post(strand_, [self = shared_from_this()] {
      for (size_t p = 0; p < self->peers_.size(); ++p) {
        if (self->peers_[p].we_dial) self->Dial(static_cast<int>(p));
      }
    });
  }

  void Dial(int p) {
    if (stopping_) return;
    PeerState& st = peers_[p];
    auto resolver = std::make_shared<tcp::resolver>(strand_);
    resolver->async_resolve(
        st.address.host, std::to_string(st.address.port),
        [self = shared_from_this(), p, resolver](const error_code& ec,
                                                 tcp::resolver::results_type results) {
          if (self->stopping_) return;
          PeerState& st = self->peers_[p];
          const std::string where = st.address.host + ":" + std::to_string(st.address.port);
          if (ec) {
            self->DialFailed(p, "cannot resolve " + where + ": " + ec.message());
            return;
          }
          auto socket = std::make_shared<tcp::socket>(asio::make_strand(self->io_));
          asio::async_connect(
              *socket, results,
              asio::bind_executor(self->strand_, [self, p, socket, where](const error_code& ec,
                                                                          const tcp::endpoint&) {
                if (self->stopping_) return;
                if (ec) {
                  self->DialFailed(p, "connect to " + where + " failed: " + ec.message());
                  return;
                }
                error_code ignored;
                socket->set_option(tcp::no_delay(true), ignored);
                auto link = std::make_shared<PeerLink>(
                    std::move(*socket), *self->tls_, PeerLink::Role::kDialer, self->self_index_,
                    self->fleet_[self->self_index_], p, self->options_.timing, self);
                self->all_[link.get()] = Started{link, {}};
                link->Start();
              }));
        });
  }

  void DialFailed(int p, const std::string& reason) {
    PeerState& st = peers_[p];
    {
      std::lock_guard<std::mutex> lock(mu_);
      st.info.last_error = reason;
    }
    if (st.attempt == 0) log_->warn("peer {}: {}", fleet_[p], reason);
    else log_->debug("peer {}: {}", fleet_[p], reason);
    ScheduleDial(p);
  }

  void ScheduleDial(int p) {
    PeerState& st = peers_[p];
    const auto initial = options_.backoff_initial.count();
    const auto cap = options_.backoff_max.count();
    int64_t delay = initial;
    for (int i = 0; i < st.attempt && delay < cap; ++i) delay *= 2;
    delay = std::min<int64_t>(delay, cap);
    // Jitter: uniform in [delay / 2, delay], so restarted fleets do not redial in lockstep.
    std::uniform_int_distribution<int64_t> dist(delay / 2, std::max<int64_t>(delay, 1));
    const auto wait = std::chrono::milliseconds(dist(jitter_));
    ++st.attempt;
    st.retry_timer->expires_after(wait);
    st.retry_timer->async_wait([self = shared_from_this(), p](const error_code& ec) {
      if (!ec) self->Dial(p);
    });
  }

  void Stop() {
    asio::post(strand_, [self = shared_from_this()] {
      if (self->stopping_) return;
      self->stopping_ = true;
      error_code ignored;
      self->acceptor_.close(ignored);
      for (auto& st : self->peers_) {
        if (st.retry_timer) st.retry_timer->cancel();
      }
      self->refusal_timer_.cancel();
      self->refusals_.EndIntervals(Clock::now(), /*all=*/true);
      for (auto& [ptr, started] : self->all_) {
        if (auto link = started.link.lock()) link->Close("mesh stopping");
      }
    });
  }

  // ---- refusal log (mesh strand; MeshOptions::refusal_log_interval) ----
  // Wakes up when the earliest open interval ends (if it is not waiting already).
  void ArmRefusalTimer() {
    if (refusal_timer_armed_ || stopping_) return;
    const auto deadline = refusals_.NextDeadline();
    if (!deadline) return;
    refusal_timer_armed_ = true;
    refusal_timer_.expires_at(*deadline);
    refusal_timer_.async_wait([self = shared_from_this()](const error_code& ec) {
      self->refusal_timer_armed_ = false;
      if (ec || self->stopping_) return;
      self->refusals_.EndIntervals(Clock::now(), /*all=*/false);
      self->ArmRefusalTimer();
    });
  }

  asio::io_context& io_;
  asio::strand<asio::io_context::executor_type> strand_;
  MeshOptions options_;
  std::shared_ptr<asio::ssl::context> tls_;
  std::shared_ptr<spdlog::logger> log_;
  std::vector<std::string> fleet_;
  int self_index_;
  tcp::acceptor acceptor_;
  std::atomic<uint16_t> listen_port_{0};
  std::atomic<MeshListener*> listener_{nullptr};
  mutable std::mutex progress_mu_;
  std::pair<uint64_t, uint64_t> progress_{0, 0};  // guarded by progress_mu_
  bool stopping_ = false;  // strand
  struct Pending {
    std::string address;  // source IP address
    uint64_t serial = 0;  // acceptance order: lowest is oldest
    std::weak_ptr<PeerLink> link;
  };
  std::map<PeerLink*, Pending> pending_;  // strand: accepted, not yet authenticated (slots)
  struct AwaitingHello {
    std::weak_ptr<PeerLink> link;
    uint64_t serial = 0;
  };
  std::map<int, AwaitingHello> awaiting_hello_;  // strand: accepted, authenticated, by peer
  uint64_t pending_serial_ = 0;           // strand
  struct Started {
    std::weak_ptr<PeerLink> link;
    std::string source;  // accepted: the source IP address; dialed: empty
  };
  std::map<PeerLink*, Started> all_;  // strand: every started link
  RefusalLog refusals_;               // strand: refused connections, logged once per interval
  asio::steady_timer refusal_timer_;  // strand: ends refusals_' earliest open interval
  bool refusal_timer_armed_ = false;  // strand
  std::mt19937_64 jitter_;

  mutable std::mutex mu_;  // guards PeerState::link and ::info for readers on other threads
  mutable std::condition_variable_any cv_;
  std::vector<PeerState> peers_;
};

Result<std::unique_ptr<PeerMesh>> PeerMesh::Create(asio::io_context& io,
                                                   const MeshOptions& options,
                                                   std::shared_ptr<asio::ssl::context> tls,
                                                   std::shared_ptr<spdlog::logger> log) {
  PA_RETURN_IF_ERROR(ValidatePeerId(options.self_id));
  std::vector<std::string> fleet{options.self_id};
  for (const auto& p : options.peers) {
    PA_RETURN_IF_ERROR(ValidatePeerId(p.id));
    if (p.id == options.self_id) {
      return Status::InvalidArgument("peer '" + p.id + "' is this peer itself");
    }
    if (std::find(fleet.begin(), fleet.end(), p.id) != fleet.end()) {
      return Status::InvalidArgument("peer '" + p.id + "' is listed twice");
    }
    fleet.push_back(p.id);
  }
  if (tls == nullptr) return Status::InvalidArgument("mesh needs a TLS context");
  if (log == nullptr) return Status::InvalidArgument("mesh needs a logger");
  std::sort(fleet.begin(), fleet.end());
  const int self_index = static_cast<int>(
      std::find(fleet.begin(), fleet.end(), options.self_id) - fleet.begin());
  auto impl = std::make_shared<Impl>(io, options, std::move(tls), std::move(log), fleet,
                                     self_index);
  return std::unique_ptr<PeerMesh>(new PeerMesh(std::move(impl), fleet, self_index));
}

PeerMesh::PeerMesh(std::shared_ptr<Impl> impl, std::vector<std::string> fleet, int self_index)
    : impl_(std::move(impl)), fleet_(std::move(fleet)), self_index_(self_index) {}

PeerMesh::~PeerMesh() { Stop(); }

void PeerMesh::SetListener(MeshListener* listener) { impl_->listener_.store(listener); }
Status PeerMesh::Listen() { return impl_->Listen(); }
uint16_t PeerMesh::listen_port() const { return impl_->listen_port_.load(); }

void PeerMesh::SetPeerAddress(const std::string& id, const std::string& host, uint16_t port) {
  for (auto& st : impl_->peers_) {
    if (st.info.peer_id == id) st.address = PeerAddress{id, host, port};
  }
}

void PeerMesh::StartDialing() { impl_->StartDialing(); }

bool PeerMesh::Send(int peer, std::shared_ptr<const Bytes> frame) {
  if (peer < 0 || peer >= parties() || peer == self_index_) return false;
  std::shared_ptr<PeerLink> link;
  {
    std::lock_guard<std::mutex> lock(impl_->mu_);
    link = impl_->peers_[peer].link;
  }
  return link != nullptr && link->TrySend(std::move(frame));
}

void PeerMesh::Disconnect(int peer, const std::string& reason) {
  if (peer < 0 || peer >= parties() || peer == self_index_) return;
  std::shared_ptr<PeerLink> link;
  {
    std::lock_guard<std::mutex> lock(impl_->mu_);
    link = impl_->peers_[peer].link;
  }
  if (link) link->Close(reason);
}

bool PeerMesh::IsUp(int peer) const {
  if (peer < 0 || peer >= parties() || peer == self_index_) return false;
  std::lock_guard<std::mutex> lock(impl_->mu_);
  return impl_->peers_[peer].info.up;
}

bool PeerMesh::Linked(int peer) const {
  if (peer < 0 || peer >= parties() || peer == self_index_) return false;
  return impl_->peers_[peer].linked;  // fixed at Create
}

bool PeerMesh::WaitAllUp(std::chrono::steady_clock::time_point deadline) const {
  std::unique_lock<std::mutex> lock(impl_->mu_);
  return impl_->cv_.wait_until(lock, deadline, [&] {
    for (size_t p = 0; p < impl_->peers_.size(); ++p) {
      if (static_cast<int>(p) != self_index_ && impl_->peers_[p].linked &&
          !impl_->peers_[p].info.up) {
        return false;
      }
    }
    return true;
  });
}

std::vector<LinkInfo> PeerMesh::Links() const {
  std::lock_guard<std::mutex> lock(impl_->mu_);
  std::vector<LinkInfo> out;
  for (const auto& st : impl_->peers_) {
    LinkInfo info = st.info;
    if (st.link) {
      info.bytes_sent = st.link->bytes_sent();
      info.bytes_received = st.link->bytes_received();
    }
    out.push_back(info);
  }
  return out;
}

void PeerMesh::Stop() { impl_->Stop(); }

void PeerMesh::SetLocalProgress(uint64_t session, uint64_t step) {
  impl_->SetLocalProgress(session, step);
}

IoThread::IoThread()
    : work_(std::make_unique<asio::executor_work_guard<asio::io_context::executor_type>>(
          io_.get_executor())),
      thread_([this] { io_.run(); }) {}

IoThread::~IoThread() { Stop(); }

void IoThread::Stop() {
  if (!thread_.joinable()) return;
  // Let pending close handlers run out (they break link <-> mesh references), then stop.
  work_.reset();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (!io_.stopped() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  io_.stop();
  thread_.join();
}

}  // namespace privauctiond::net
