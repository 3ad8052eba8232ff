// The local API server (api_server.h).
#include "privauctiond/api_server.h"

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <deque>
#include <mutex>
#include <unordered_map>

#include <boost/asio/bind_executor.hpp>
#include <boost/asio/local/stream_protocol.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/write.hpp>
#include <grp.h>
#include <openssl/crypto.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include "privauctiond/api_protocol.h"
#include "privauctiond/logging.h"

namespace privauctiond {

namespace asio = boost::asio;
using asio::local::stream_protocol;
using boost::system::error_code;
using privauction::Result;
using privauction::Status;

namespace {

std::string Errno(int e) { return std::strerror(e); }

void Wipe(std::string& s) {
  if (!s.empty()) OPENSSL_cleanse(s.data(), s.size());
  s.clear();
}

std::string Who(const ClientCredentials& c) {
  return "pid " + std::to_string(c.pid) + " uid " + std::to_string(c.uid);
}

// "5 s", "300 ms".
std::string Duration(std::chrono::milliseconds d) {
  const auto ms = d.count();
  return ms % 1000 == 0 ? std::to_string(ms / 1000) + " s" : std::to_string(ms) + " ms";
}

using Clock = std::chrono::steady_clock;

constexpr size_t kMaxQueuedLines = 16;     // read pauses beyond this many unhandled lines
constexpr size_t kMaxQueuedWrites = 16;    // ... or this many unsent responses
// A watcher that leaves this many events unread is closed (it reads too slowly).
constexpr size_t kMaxWatchBacklog = 256;
constexpr auto kAcceptRetry = std::chrono::milliseconds(100);

}  // namespace

class Connection;

class ApiServer::Impl : public std::enable_shared_from_this<Impl> {
 public:
  Impl(asio::io_context& io, AuctionService& service, const ApiConfig& config,
       std::string version, std::shared_ptr<spdlog::logger> log)
      : io_(io),
        service_(service),
        config_(config),
        version_(std::move(version)),
        log_(std::move(log)),
        strand_(asio::make_strand(io)),
        acceptor_(strand_),
        retry_(strand_),
        refusal_timer_(strand_) {}

  Status BindPath();
  Status AdoptFd(int fd);
  void Start() {
    asio::post(strand_, [self = shared_from_this()] { self->Accept(); });
  }
  void Stop();
  void Remove(uint64_t id) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = connections_.find(id);
    if (it == connections_.end()) return;
    auto uid = per_uid_.find(it->second.uid);
    if (uid != per_uid_.end() && --uid->second <= 0) per_uid_.erase(uid);
    connections_.erase(it);
  }
  size_t Count() const {
    std::lock_guard<std::mutex> lock(mu_);
    return connections_.size();
  }

  AuctionService& service() { return service_; }
  const ApiConfig& config() const { return config_; }
  const std::string& version() const { return version_; }
  spdlog::logger& log() { return *log_; }
  const std::string& path() const { return path_; }

 private:
  void Accept();
  void OnAccept(const error_code& ec, stream_protocol::socket socket);
  void Refuse(stream_protocol::socket socket, std::string message);
  void LogRefusal(const std::string& line, bool per_uid);
  void FlushRefusals();

  struct Entry {
    std::weak_ptr<Connection> connection;
    int uid = -1;  // SO_PEERCRED, -1 when unknown
  };

  asio::io_context& io_;
  AuctionService& service_;
  const ApiConfig config_;
  const std::string version_;
  const std::shared_ptr<spdlog::logger> log_;
  asio::strand<asio::io_context::executor_type> strand_;
  stream_protocol::acceptor acceptor_;  // strand_
  asio::steady_timer retry_;            // strand_: accept retry after EMFILE and the like
  std::string path_;                    // set once before Start
  bool bound_ = false;                  // set before Start, then read-only: Bind made the file
  std::atomic<bool> stopping_{false};   // Stop was called
  bool stopped_ = false;                // strand_: the acceptor is closed
  uint64_t next_id_ = 1;                // strand_
  // Refusal logging (strand_): one line, then none until next_refusal_log_; those left out
  // are counted and logged by refusal_timer_ at next_refusal_log_.
  asio::steady_timer refusal_timer_;
  Clock::time_point next_refusal_log_ = Clock::time_point::min();
  uint64_t suppressed_busy_ = 0;  // over max_clients
  uint64_t suppressed_uid_ = 0;   // over the per-uid cap
  std::string last_suppressed_;   // the log line of the last one left out
  mutable std::mutex mu_;
  std::unordered_map<uint64_t, Entry> connections_;  // mu_
  std::unordered_map<int, int> per_uid_;              // mu_: open connections by uid
};

// One client. Every member is touched on strand_ only.
class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(std::shared_ptr<ApiServer::Impl> server, stream_protocol::socket socket,
             ClientCredentials client, uint64_t id)
      : server_(std::move(server)),
        socket_(std::move(socket)),
        strand_(socket_.get_executor()),
        timer_(strand_),
        deadline_(strand_),
        client_(client),
        id_(id),
        last_activity_(Clock::now()) {}
  ~Connection() {
    for (Line& l : lines_) {
      if (l) Wipe(*l);
    }
    Wipe(partial_);
    OPENSSL_cleanse(buf_.data(), buf_.size());
  }

  void Start() {
    asio::post(strand_, [self = shared_from_this()] {
      self->MaybeRead();
      self->ArmDeadline();
    });
  }
  void Close() {
    asio::post(strand_, [self = shared_from_this()] { self->DoClose(); });
  }

 private:
  // A complete line, or nullopt for one that was too long.
  using Line = std::optional<std::string>;

  void MaybeRead();
  void OnRead(const error_code& ec, size_t n);
  void Split(const char* data, size_t n);
  void ProcessNext();
  void Handle(const std::string& line);
  void HandleResult(const ResultRequest& request);
  void FinishHeld(const AuctionResult& result);
  void HandleWatch(const WatchRequest& request);
  void OnEvent(const AuctionEvent& event);
  void EndWatch();
  void Respond(std::string response);
  void Write();
  void DoClose();
  bool PeerHungUp();
  void ArmDeadline();
  void OnDeadline(bool partial);

  std::shared_ptr<ApiServer::Impl> server_;
  stream_protocol::socket socket_;
  asio::any_io_executor strand_;  // the socket's executor: a strand of its own
  asio::steady_timer timer_;      // a held result's wait
  // The line or idle deadline (ArmDeadline): none while a result is held.
  asio::steady_timer deadline_;
  const ClientCredentials client_;
  const uint64_t id_;
  Clock::time_point last_activity_;  // accepted, bytes read, an answer sent, a held result ended
  Clock::time_point line_started_;   // the first byte of the line being read arrived
  uint64_t deadline_generation_ = 0;  // bumps at every ArmDeadline; stale expiries see it
  std::array<char, 4096> buf_{};
  std::string partial_;       // the line being read
  bool discarding_ = false;   // skipping the rest of a too long line
  std::deque<Line> lines_;    // read, not yet handled
  bool reading_ = false;
  bool eof_ = false;          // the client sends no more
  bool busy_ = false;         // a result is held
  std::string held_auction_;
  uint64_t held_handle_ = 0;  // OnFinal handle of the held result
  uint64_t generation_ = 0;   // bumps whenever a held result ends; stale callbacks see it
  // A watch (busy_ too: no other request is handled while it runs).
  bool watching_ = false;
  uint64_t watch_handle_ = 0;
  std::optional<std::string> watch_auction_;
  std::deque<std::string> writes_;
  bool writing_ = false;
  bool closed_ = false;
};

void Connection::MaybeRead() {
  if (closed_ || reading_ || eof_ || lines_.size() >= kMaxQueuedLines ||
      writes_.size() >= kMaxQueuedWrites) {
    return;
  }
  reading_ = true;
  socket_.async_read_some(asio::buffer(buf_),
                          asio::bind_executor(strand_, [self = shared_from_this()](
                                                           const error_code& ec, size_t n) {
                            self->OnRead(ec, n);
                          }));
}

void Connection::OnRead(const error_code& ec, size_t n) {
  reading_ = false;
  if (closed_) return;
  if (ec) {
    if (ec != asio::error::eof || PeerHungUp()) {
      DoClose();  // gone: nothing more can be answered
      return;
    }
    eof_ = true;  // half-closed: answer what was sent, then close
    if (!partial_.empty() && !discarding_) lines_.emplace_back(partial_);
    Wipe(partial_);
  } else {
    last_activity_ = Clock::now();
    Split(buf_.data(), n);
    OPENSSL_cleanse(buf_.data(), n);
  }
  ProcessNext();
  MaybeRead();
}

// Cuts a chunk into lines of at most max_request_bytes, newline included.
void Connection::Split(const char* data, size_t n) {
  const size_t max = server_->config().max_request_bytes;
  size_t start = 0;
  while (start < n) {
    const char* nl = static_cast<const char*>(std::memchr(data + start, '\n', n - start));
    const size_t end = nl ? static_cast<size_t>(nl - data) : n;
    if (discarding_) {
      if (!nl) return;
      discarding_ = false;
      start = end + 1;
      continue;
    }
    const size_t take = end - start;
    if (partial_.empty() && take > 0) line_started_ = last_activity_;  // a new line begins
    if (partial_.size() + take + 1 > max) {  // + 1: the newline it needs
      Wipe(partial_);
      lines_.emplace_back(std::nullopt);
      if (!nl) {
        discarding_ = true;
        return;
      }
      start = end + 1;
      continue;
    }
    if (partial_.capacity() < max) partial_.reserve(max);  // one buffer, never reallocated
    partial_.append(data + start, take);
    if (!nl) return;
    lines_.emplace_back(partial_);
    Wipe(partial_);
    start = end + 1;
  }
}

bool Connection::PeerHungUp() {
  struct pollfd p = {socket_.native_handle(), POLLIN, 0};
  return ::poll(&p, 1, 0) == 1 && (p.revents & (POLLHUP | POLLERR)) != 0;
}

void Connection::ProcessNext() {
  while (!closed_ && !busy_ && !lines_.empty()) {
    Line line = std::move(lines_.front());
    lines_.pop_front();
    if (!line.has_value()) {
      const ApiError e{ApiErrorCode::kTooLarge,
                       "the request line exceeds " +
                           std::to_string(server_->config().max_request_bytes) + " bytes"};
      server_->log().info("api: {}: request refused: too_large", Who(client_));
      Respond(EncodeError(e));
      continue;
    }
    Handle(*line);
    Wipe(*line);
  }
  if (eof_ && !busy_ && lines_.empty() && !writing_ && writes_.empty()) {
    DoClose();
    return;
  }
  ArmDeadline();
}

// Not while a result is held (its own timer ends that wait). A line being read must end within
// line_timeout of its first byte; otherwise the connection must see a request or send an answer
// within idle_timeout. Re-armed after every read, answer and end of a held result.
void Connection::ArmDeadline() {
  if (closed_) return;
  const uint64_t generation = ++deadline_generation_;
  if (busy_) {
    deadline_.cancel();
    return;
  }
  const ApiConfig& config = server_->config();
  const bool partial = !partial_.empty() || discarding_;
  deadline_.expires_at(partial ? line_started_ + config.line_timeout
                               : last_activity_ + config.idle_timeout);
  deadline_.async_wait([self = shared_from_this(), generation, partial](const error_code& ec) {
    if (ec || self->closed_ || self->deadline_generation_ != generation) return;
    self->OnDeadline(partial);
  });
}

// One timeout line if it can go out at once (nothing else is being written: a client that
// reads nothing gets nothing), then the connection closes.
void Connection::OnDeadline(bool partial) {
  const ApiConfig& config = server_->config();
  const std::string why =
      partial ? "request line not finished within " + Duration(config.line_timeout)
              : "idle for " + Duration(config.idle_timeout) + " (no request)";
  server_->log().info("api: {}: connection closed: {}", Who(client_), why);
  if (!writing_ && writes_.empty()) {
    const std::string line =
        EncodeError({ApiErrorCode::kTimeout, why + "; closing the connection"});
    (void)!::send(socket_.native_handle(), line.data(), line.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  }
  DoClose();
}

void Connection::Handle(const std::string& line) {
  AuctionService& service = server_->service();
  spdlog::logger& log = server_->log();
  std::variant<ApiRequest, ApiError> parsed = ParseRequest(line);
  if (auto* error = std::get_if<ApiError>(&parsed)) {
    log.info("api: {}: request refused: {}: {}", Who(client_), ApiErrorName(error->code),
             error->message);
    Respond(EncodeError(*error));
    return;
  }
  ApiRequest& request = std::get<ApiRequest>(parsed);
  if (auto* submit = std::get_if<SubmitRequest>(&request)) {
    const std::string auction = submit->auction;
    const size_t count = submit->values.size();
    submit->client = client_;
    if (auto error = service.Submit(std::move(*submit))) {
      LogWith(log, spdlog::level::info, LogFields::Auction(auction),
              "api: {}: submit of {} values refused: {}: {}", Who(client_), count,
              ApiErrorName(error->code), error->message);
      Respond(EncodeError(*error));
    } else {
      LogWith(log, spdlog::level::info, LogFields::Auction(auction),
              "api: {} gid {}: submit of {} values accepted", Who(client_), client_.gid, count);
      Respond(EncodeAck(auction, "accepted"));
    }
  } else if (auto* withdraw = std::get_if<WithdrawRequest>(&request)) {
    if (auto error = service.Withdraw(withdraw->auction)) {
      LogWith(log, spdlog::level::info, LogFields::Auction(withdraw->auction),
              "api: {}: withdraw refused: {}: {}", Who(client_), ApiErrorName(error->code),
              error->message);
      Respond(EncodeError(*error));
    } else {
      LogWith(log, spdlog::level::info, LogFields::Auction(withdraw->auction),
              "api: {}: submission withdrawn", Who(client_));
      Respond(EncodeAck(withdraw->auction, "withdrawn"));
    }
  } else if (auto* result = std::get_if<ResultRequest>(&request)) {
    HandleResult(*result);
  } else if (auto* watch = std::get_if<WatchRequest>(&request)) {
    HandleWatch(*watch);
  } else {
    Respond(EncodeStatus(service.Status(), server_->version()));
  }
}

void Connection::HandleResult(const ResultRequest& request) {
  AuctionService& service = server_->service();
  std::variant<AuctionResult, ApiError> now = service.Result(request.auction);
  if (auto* error = std::get_if<ApiError>(&now)) {
    Respond(EncodeError(*error));
    return;
  }
  const AuctionResult& result = std::get<AuctionResult>(now);
  if (result.state != AuctionResult::State::kPending || request.wait.count() == 0) {
    Respond(EncodeResult(request.auction, result));
    return;
  }
  busy_ = true;
  held_auction_ = request.auction;
  const uint64_t generation = ++generation_;
  std::weak_ptr<Connection> weak = weak_from_this();
  held_handle_ = service.OnFinal(request.auction, [weak, generation](const AuctionResult& r) {
    if (auto self = weak.lock()) {
      asio::post(self->strand_, [self, generation, r] {
        if (self->busy_ && self->generation_ == generation) self->FinishHeld(r);
      });
    }
  });
  if (held_handle_ == 0) {  // the auction vanished (expired) in between: answer with what is
    busy_ = false;
    ++generation_;
    std::variant<AuctionResult, ApiError> again = service.Result(request.auction);
    if (auto* error = std::get_if<ApiError>(&again)) {
      Respond(EncodeError(*error));
    } else {
      Respond(EncodeResult(request.auction, std::get<AuctionResult>(again)));
    }
    return;
  }
  timer_.expires_after(request.wait);
  timer_.async_wait([self = shared_from_this(), generation](const error_code& ec) {
    if (ec || !self->busy_ || self->generation_ != generation) return;
    self->server_->service().CancelOnFinal(self->held_handle_);
    std::variant<AuctionResult, ApiError> late = self->server_->service().Result(self->held_auction_);
    AuctionResult pending;  // the auction may have expired meanwhile: still "pending" to us
    self->FinishHeld(std::holds_alternative<AuctionResult>(late) ? std::get<AuctionResult>(late)
                                                                 : pending);
  });
}

void Connection::FinishHeld(const AuctionResult& result) {
  busy_ = false;
  ++generation_;
  held_handle_ = 0;
  timer_.cancel();
  last_activity_ = Clock::now();
  // A line begun while the result was held gets its full time from now.
  if (!partial_.empty() || discarding_) line_started_ = last_activity_;
  Respond(EncodeResult(held_auction_, result));
  held_auction_.clear();
  ProcessNext();
  MaybeRead();
}

// Registers first, then answers "watching" and, for one auction that is final already, its
// result event at once (an event that raced with the registration is dropped by EndWatch).
void Connection::HandleWatch(const WatchRequest& request) {
  AuctionService& service = server_->service();
  busy_ = true;
  watching_ = true;
  watch_auction_ = request.auction;
  std::weak_ptr<Connection> weak = weak_from_this();
  watch_handle_ = service.Watch([weak](const AuctionEvent& e) {
    if (auto self = weak.lock()) {
      asio::post(self->strand_, [self, e] { self->OnEvent(e); });
    }
  });
  LogWith(server_->log(), spdlog::level::debug,
          request.auction ? LogFields::Auction(*request.auction) : LogFields{},
          "api: {}: watching {}", Who(client_), request.auction ? "one auction" : "every auction");
  Respond(EncodeWatching(request.auction));
  if (request.auction) {
    std::variant<AuctionResult, ApiError> now = service.Result(*request.auction);
    if (auto* r = std::get_if<AuctionResult>(&now); r && r->state != AuctionResult::State::kPending) {
      AuctionEvent e;
      e.kind = AuctionEvent::Kind::kResult;
      e.auction = *request.auction;
      e.result = *r;
      OnEvent(e);
    }
  }
  ArmDeadline();
}

void Connection::OnEvent(const AuctionEvent& event) {
  if (!watching_ || closed_) return;
  if (watch_auction_ && event.auction != *watch_auction_) return;
  if (writes_.size() >= kMaxWatchBacklog) {
    server_->log().info("api: {}: watch closed: {} events unread", Who(client_), writes_.size());
    DoClose();
    return;
  }
  Respond(EncodeEvent(event));
  if (watch_auction_ && event.kind == AuctionEvent::Kind::kResult) EndWatch();
}

// A watch of one auction ends after its result; the connection takes requests again.
void Connection::EndWatch() {
  server_->service().CancelWatch(watch_handle_);
  watch_handle_ = 0;
  watching_ = false;
  watch_auction_.reset();
  busy_ = false;
  last_activity_ = Clock::now();
  if (!partial_.empty() || discarding_) line_started_ = last_activity_;
  ProcessNext();
  MaybeRead();
}

void Connection::Respond(std::string response) {
  if (closed_) return;
  writes_.push_back(std::move(response));
  Write();
}

void Connection::Write() {
  if (writing_ || writes_.empty() || closed_) return;
  writing_ = true;
  asio::async_write(socket_, asio::buffer(writes_.front()),
                    asio::bind_executor(strand_, [self = shared_from_this()](
                                                     const error_code& ec, size_t) {
                      self->writing_ = false;
                      if (self->closed_) return;
                      if (ec) {
                        self->DoClose();
                        return;
                      }
                      self->writes_.pop_front();
                      self->last_activity_ = Clock::now();
                      self->Write();
                      self->ProcessNext();
                      self->MaybeRead();
                    }));
}

void Connection::DoClose() {
  if (closed_) return;
  closed_ = true;
  if (watching_) {
    server_->service().CancelWatch(watch_handle_);
    watching_ = false;
  } else if (busy_) {
    server_->service().CancelOnFinal(held_handle_);
  }
  if (busy_) {
    busy_ = false;
    ++generation_;
  }
  timer_.cancel();
  deadline_.cancel();
  error_code ignored;
  socket_.shutdown(stream_protocol::socket::shutdown_both, ignored);
  socket_.close(ignored);
  for (Line& l : lines_) {
    if (l) Wipe(*l);
  }
  lines_.clear();
  server_->Remove(id_);
}

Status ApiServer::Impl::BindPath() {
  path_ = config_.socket;
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      return Status::FailedPrecondition("api socket " + path_ + ": exists and is not a socket");
    }
    // A socket file: live if someone accepts on it, stale (a crash) otherwise.
    stream_protocol::socket probe(io_);
    error_code ec;
    probe.connect(stream_protocol::endpoint(path_), ec);
    if (!ec) {
      return Status::FailedPrecondition("api socket " + path_ +
                                        ": in use (is another privauctiond running?)");
    }
    if (::unlink(path_.c_str()) != 0 && errno != ENOENT) {
      return Status::FailedPrecondition("api socket " + path_ + ": cannot remove the stale socket: " +
                                        Errno(errno));
    }
    log_->info("api: removed stale socket {}", path_);
  }
  gid_t gid = static_cast<gid_t>(-1);
  if (!config_.group.empty()) {
    struct group gr {};
    struct group* found = nullptr;
    std::vector<char> buf(16384);
    const int rc = ::getgrnam_r(config_.group.c_str(), &gr, buf.data(), buf.size(), &found);
    if (rc != 0 || found == nullptr) {
      return Status::FailedPrecondition("api group \"" + config_.group + "\": " +
                                        (rc != 0 ? Errno(rc) : std::string("no such group")));
    }
    gid = gr.gr_gid;
  }
  error_code ec;
  acceptor_.open(stream_protocol(), ec);
  if (!ec) acceptor_.bind(stream_protocol::endpoint(path_), ec);
  if (ec) {
    acceptor_.close(ec);
    return Status::FailedPrecondition("api socket " + path_ + ": cannot bind: " + ec.message());
  }
  const auto fail = [&](const std::string& what) {
    error_code ignored;
    acceptor_.close(ignored);
    ::unlink(path_.c_str());
    return Status::FailedPrecondition("api socket " + path_ + ": " + what);
  };
  // Mode and group before listen(): nobody can connect before the file is locked down.
  if (::chmod(path_.c_str(), static_cast<mode_t>(config_.mode)) != 0) {
    return fail(fmt::format("cannot set mode {:04o}: {}", config_.mode, Errno(errno)));
  }
  if (gid != static_cast<gid_t>(-1) && ::chown(path_.c_str(), static_cast<uid_t>(-1), gid) != 0) {
    return fail("cannot give it to group \"" + config_.group + "\": " + Errno(errno));
  }
  acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) return fail("cannot listen: " + ec.message());
  bound_ = true;
  return Status::Ok();
}

Status ApiServer::Impl::AdoptFd(int fd) {
  error_code ec;
  acceptor_.assign(stream_protocol(), fd, ec);
  if (ec) {
    ::close(fd);
    return Status::FailedPrecondition("api socket fd " + std::to_string(fd) + ": " + ec.message());
  }
  const stream_protocol::endpoint local = acceptor_.local_endpoint(ec);
  path_ = ec ? "fd " + std::to_string(fd) : local.path();
  return Status::Ok();
}

void ApiServer::Impl::Accept() {
  if (stopped_) return;
  acceptor_.async_accept(
      asio::make_strand(io_),
      asio::bind_executor(strand_, [self = shared_from_this()](const error_code& ec,
                                                               stream_protocol::socket socket) {
        self->OnAccept(ec, std::move(socket));
      }));
}

void ApiServer::Impl::OnAccept(const error_code& ec, stream_protocol::socket socket) {
  if (stopped_ || ec == asio::error::operation_aborted) return;
  if (ec) {  // EMFILE, ENOBUFS, ...: keep serving, try again shortly
    log_->warn("api: accept failed: {}", ec.message());
    retry_.expires_after(kAcceptRetry);
    retry_.async_wait([self = shared_from_this()](const error_code& e) {
      if (!e) self->Accept();
    });
    return;
  }
  ClientCredentials client;
  struct ucred cred {};
  socklen_t len = sizeof(cred);
  if (::getsockopt(socket.native_handle(), SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0) {
    client = {static_cast<int>(cred.pid), static_cast<int>(cred.uid), static_cast<int>(cred.gid)};
  }
  const int cap = config_.PerUidCap();
  std::shared_ptr<Connection> connection;
  bool full = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    full = connections_.size() >= static_cast<size_t>(config_.max_clients);
    const auto uid = per_uid_.find(client.uid);
    if (!full && (uid == per_uid_.end() || uid->second < cap)) {
      const uint64_t id = next_id_++;
      connection = std::make_shared<Connection>(shared_from_this(), std::move(socket), client, id);
      connections_[id] = {connection, client.uid};
      ++per_uid_[client.uid];
    }
  }
  if (connection) {
    connection->Start();
  } else if (full) {
    LogRefusal(fmt::format("api: {}: refused: busy ({} clients connected)", Who(client),
                           config_.max_clients),
               false);
    Refuse(std::move(socket), "too many clients (at most " + std::to_string(config_.max_clients) +
                                  " at once); try again later");
  } else {
    LogRefusal(fmt::format("api: {}: refused: busy ({} connections of uid {} open, the per-uid "
                           "cap)",
                           Who(client), cap, client.uid),
               true);
    Refuse(std::move(socket), "too many connections of uid " + std::to_string(client.uid) +
                                  " (at most " + std::to_string(cap) +
                                  " at once per uid); try again later");
  }
  Accept();
}

// At most one refusal line per refusal_log_interval; the ones left out are counted in one line
// at the end of the interval.
void ApiServer::Impl::LogRefusal(const std::string& line, bool per_uid) {
  const Clock::time_point now = Clock::now();
  const bool counting = suppressed_busy_ + suppressed_uid_ > 0;
  if (!counting && now >= next_refusal_log_) {
    log_->warn("{}", line);
    next_refusal_log_ = now + config_.refusal_log_interval;
    return;
  }
  ++(per_uid ? suppressed_uid_ : suppressed_busy_);
  last_suppressed_ = line;
  if (counting) return;
  refusal_timer_.expires_at(next_refusal_log_);
  refusal_timer_.async_wait([self = shared_from_this()](const error_code& ec) {
    if (!ec) self->FlushRefusals();
  });
}

void ApiServer::Impl::FlushRefusals() {
  const uint64_t n = suppressed_busy_ + suppressed_uid_;
  if (n == 0) return;
  log_->warn("api: {} more connection{} refused in the last {} ({} over max_clients, {} over the "
             "per-uid cap; the last: {})",
             n, n == 1 ? "" : "s", Duration(config_.refusal_log_interval), suppressed_busy_,
             suppressed_uid_, last_suppressed_);
  suppressed_busy_ = suppressed_uid_ = 0;
  last_suppressed_.clear();
  next_refusal_log_ = Clock::now() + config_.refusal_log_interval;
}

void ApiServer::Impl::Refuse(stream_protocol::socket socket, std::string message) {
  auto s = std::make_shared<stream_protocol::socket>(std::move(socket));
  auto line = std::make_shared<std::string>(EncodeError({ApiErrorCode::kBusy, std::move(message)}));
  asio::async_write(*s, asio::buffer(*line), [s, line](const error_code&, size_t) {
    error_code ignored;
    s->shutdown(stream_protocol::socket::shutdown_both, ignored);
    s->close(ignored);
  });
}

void ApiServer::Impl::Stop() {
  if (stopping_.exchange(true)) return;
  // The file goes at once, so that a new daemon can bind it; the descriptors close on the
  // strands (never waited for: Stop may run on the only io thread).
  if (bound_) ::unlink(path_.c_str());
  std::vector<std::shared_ptr<Connection>> open;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& [id, entry] : connections_) {
      if (auto c = entry.connection.lock()) open.push_back(std::move(c));
    }
  }
  for (auto& c : open) c->Close();
  asio::post(strand_, [self = shared_from_this()] {
    self->stopped_ = true;
    error_code ignored;
    self->FlushRefusals();
    self->refusal_timer_.cancel();
    self->retry_.cancel();
    self->acceptor_.close(ignored);
  });
}

ApiServer::ApiServer(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}
ApiServer::~ApiServer() { Stop(); }

Result<std::unique_ptr<ApiServer>> ApiServer::Bind(asio::io_context& io, AuctionService& service,
                                                   const ApiConfig& config, std::string version,
                                                   std::shared_ptr<spdlog::logger> log) {
  auto impl = std::make_shared<Impl>(io, service, config, std::move(version), std::move(log));
  PA_RETURN_IF_ERROR(impl->BindPath());
  impl->log().info("api: listening on {} (mode {:04o}{}{})", impl->path(), config.mode,
                   config.group.empty() ? "" : ", group ", config.group);
  return std::unique_ptr<ApiServer>(new ApiServer(std::move(impl)));
}

Result<std::unique_ptr<ApiServer>> ApiServer::Adopt(asio::io_context& io, AuctionService& service,
                                                    int fd, const ApiConfig& config,
                                                    std::string version,
                                                    std::shared_ptr<spdlog::logger> log) {
  auto impl = std::make_shared<Impl>(io, service, config, std::move(version), std::move(log));
  PA_RETURN_IF_ERROR(impl->AdoptFd(fd));
  impl->log().info("api: listening on {} (passed by systemd)", impl->path());
  return std::unique_ptr<ApiServer>(new ApiServer(std::move(impl)));
}

void ApiServer::Start() { impl_->Start(); }
void ApiServer::Stop() {
  if (impl_) impl_->Stop();
}
const std::string& ApiServer::path() const { return impl_->path(); }
size_t ApiServer::connections() const { return impl_->Count(); }

Result<std::optional<int>> ActivatedApiSocket() {
  const int n = sd_listen_fds(/*unset_environment=*/1);
  if (n < 0) return Status::InvalidArgument("socket activation: " + Errno(-n));
  if (n == 0) return std::optional<int>();
  if (n > 1) {
    return Status::InvalidArgument("socket activation: " + std::to_string(n) +
                                   " sockets passed, expected one (the API socket)");
  }
  const int fd = SD_LISTEN_FDS_START;
  if (sd_is_socket_unix(fd, SOCK_STREAM, /*listening=*/1, nullptr, 0) <= 0) {
    return Status::InvalidArgument(
        "socket activation: the passed socket is not a listening Unix stream socket");
  }
  return std::optional<int>(fd);
}

}  // namespace privauctiond
