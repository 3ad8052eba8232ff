// The local API server over a real Unix socket in a temporary directory, against a fake
// AuctionService: framing, limits, held results, concurrency, file mode and group access.
#include "privauctiond/api_server.h"

#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <grp.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include "privauction/testkit/captured_log.h"

namespace privauctiond {
namespace {

using Json = nlohmann::json;
using namespace std::chrono_literals;

// Holds results by auction id; Finalize() fires OnFinal callbacks like the real service does.
class FakeService final : public AuctionService {
 public:
  std::optional<ApiError> Submit(SubmitRequest r) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (results_.count(r.auction)) return ApiError{ApiErrorCode::kAlreadySubmitted, "already"};
    results_[r.auction] = AuctionResult{};
    submits_.push_back(std::move(r));
    return std::nullopt;
  }
  std::optional<ApiError> Withdraw(const std::string& a) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (!results_.erase(a)) return ApiError{ApiErrorCode::kUnknownAuction, "unknown"};
    return std::nullopt;
  }
  std::variant<AuctionResult, ApiError> Result(const std::string& a) const override {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = results_.find(a);
    if (it == results_.end()) return ApiError{ApiErrorCode::kUnknownAuction, "unknown"};
    return it->second;
  }
  uint64_t OnFinal(const std::string& a, std::function<void(const AuctionResult&)> done) override {
    std::unique_lock<std::mutex> lock(mu_);
    auto it = results_.find(a);
    if (it == results_.end()) return 0;
    const uint64_t h = next_++;
    if (it->second.state != AuctionResult::State::kPending) {
      const AuctionResult r = it->second;
      lock.unlock();
      done(r);
      return h;
    }
    waiters_[h] = {a, std::move(done)};
    return h;
  }
  void CancelOnFinal(uint64_t h) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (waiters_.erase(h)) ++cancelled_;
  }
  uint64_t Watch(std::function<void(const AuctionEvent&)> on_event) override {
    std::lock_guard<std::mutex> lock(mu_);
    const uint64_t h = next_++;
    watchers_[h] = std::move(on_event);
    return h;
  }
  void CancelWatch(uint64_t h) override {
    std::lock_guard<std::mutex> lock(mu_);
    watchers_.erase(h);
  }
  void Emit(const AuctionEvent& e) {
    std::vector<std::function<void(const AuctionEvent&)>> fire;
    {
      std::lock_guard<std::mutex> lock(mu_);
      for (auto& [h, f] : watchers_) fire.push_back(f);
    }
    for (auto& f : fire) f(e);
  }
  size_t watchers() const {
    std::lock_guard<std::mutex> lock(mu_);
    return watchers_.size();
  }
  ServiceStatus Status() const override {
    ServiceStatus s;
    s.self_id = "robot-01";
    return s;
  }
  void SetChangeCallback(std::function<void()>) override {}
  void UpdateTimeouts(const TimeoutConfig&) override {}
  void Shutdown() override {}

  void Finalize(const std::string& a, AuctionResult r) {
    std::vector<std::function<void(const AuctionResult&)>> fire;
    {
      std::lock_guard<std::mutex> lock(mu_);
      results_[a] = r;
      for (auto it = waiters_.begin(); it != waiters_.end();) {
        if (it->second.first == a) {
          fire.push_back(std::move(it->second.second));
          it = waiters_.erase(it);
        } else {
          ++it;
        }
      }
    }
    for (auto& f : fire) f(r);
    AuctionEvent e;
    e.kind = AuctionEvent::Kind::kResult;
    e.auction = a;
    e.result = r;
    Emit(e);
  }
  size_t waiters() const {
    std::lock_guard<std::mutex> lock(mu_);
    return waiters_.size();
  }
  int cancelled() const {
    std::lock_guard<std::mutex> lock(mu_);
    return cancelled_;
  }
  std::vector<SubmitRequest> submits() const {
    std::lock_guard<std::mutex> lock(mu_);
    return submits_;
  }

 private:
  mutable std::mutex mu_;
  std::map<std::string, AuctionResult> results_;
  std::map<uint64_t, std::pair<std::string, std::function<void(const AuctionResult&)>>> waiters_;
  std::vector<SubmitRequest> submits_;
  std::map<uint64_t, std::function<void(const AuctionEvent&)>> watchers_;
  uint64_t next_ = 1;
  int cancelled_ = 0;
};

// A blocking client with a receive timeout.
class Client {
 public:
  explicit Client(const std::string& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", path.c_str());
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
    timeval tv{10, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  }
  ~Client() { Close(); }
  bool connected() const { return connected_; }
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  void ShutdownWrite() { ::shutdown(fd_, SHUT_WR); }
  bool Send(const std::string& s) {
    size_t off = 0;
    while (off < s.size()) {
      const ssize_t n = ::send(fd_, s.data() + off, s.size() - off, MSG_NOSIGNAL);
      if (n <= 0) return false;
      off += static_cast<size_t>(n);
    }
    return true;
  }
  // One line without its newline; "" on EOF or timeout.
  std::string ReadLine() {
    while (true) {
      const size_t nl = buf_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return line;
      }
      char chunk[4096];
      const ssize_t n = ::recv(fd_, chunk, sizeof(chunk), 0);
      if (n <= 0) return "";
      buf_.append(chunk, static_cast<size_t>(n));
    }
  }
  Json Ask(const std::string& request) {
    if (!Send(request + "\n")) return Json();
    const std::string line = ReadLine();
    return line.empty() ? Json() : Json::parse(line, nullptr, false);
  }
  bool AtEof() {
    char c;
    return ::recv(fd_, &c, 1, 0) == 0;
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  std::string buf_;
};

std::string ErrorCode(const Json& j) {
  return j.is_object() && j.contains("error") ? j["error"].value("code", "") : "";
}

class ApiServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/privauctiond-api-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    ::chmod(dir_.c_str(), 0755);  // so that a dropped-privilege child can reach the socket
    config_.socket = dir_ + "/api.sock";
    config_.max_request_bytes = 1024;
    config_.max_clients = 8;
    io_thread_ = std::thread([this] { io_.run(); });
  }
  void TearDown() override {
    if (server_) server_->Stop();
    work_.reset();
    io_.stop();
    io_thread_.join();
    server_.reset();
    ::unlink(config_.socket.c_str());
    ::rmdir(dir_.c_str());
  }
  void StartServer() {
    auto s = ApiServer::Bind(io_, service_, config_, "9.9.9", log_.logger);
    ASSERT_TRUE(s.ok()) << s.status().message();
    server_ = std::move(s).value();
    server_->Start();
  }
  bool WaitUntil(const std::function<bool()>& cond, std::chrono::milliseconds limit = 5s) {
    const auto until = std::chrono::steady_clock::now() + limit;
    while (!cond()) {
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(5ms);
    }
    return true;
  }

  std::string dir_;
  ApiConfig config_;
  FakeService service_;
  privauction::testkit::CapturedLog log_;
  boost::asio::io_context io_;
  std::optional<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> work_{
      boost::asio::make_work_guard(io_)};
  std::thread io_thread_;
  std::unique_ptr<ApiServer> server_;
};

// Whether `text` holds `number` with no digit right before or after it.
bool HasNumber(const std::string& text, const std::string& number) {
  for (size_t at = text.find(number); at != std::string::npos; at = text.find(number, at + 1)) {
    const bool digit_before = at > 0 && std::isdigit(static_cast<unsigned char>(text[at - 1]));
    const size_t end = at + number.size();
    const bool digit_after = end < text.size() && std::isdigit(static_cast<unsigned char>(text[end]));
    if (!digit_before && !digit_after) return true;
  }
  return false;
}

TEST_F(ApiServerTest, SubmitResultStatusWithdraw) {
  StartServer();
  Client c(config_.socket);
  ASSERT_TRUE(c.connected());
  Json j = c.Ask(R"({"op":"submit","auction":"a1","values":[31337,-4242,777]})");
  EXPECT_EQ(j, Json::parse(R"({"ok":true,"api":1,"auction":"a1","state":"accepted"})"));
  ASSERT_EQ(service_.submits().size(), 1u);
  const SubmitRequest s = service_.submits()[0];
  EXPECT_EQ(s.values, (std::vector<int64_t>{31337, -4242, 777}));
  EXPECT_EQ(s.client.pid, static_cast<int>(::getpid()));
  EXPECT_EQ(s.client.uid, static_cast<int>(::getuid()));
  EXPECT_TRUE(log_.WaitFor({"[auction=a1]", "submit of 3 values accepted",
                            "pid " + std::to_string(::getpid()), "uid "}));
  const std::string dump = log_.Dump();
  // As whole numbers: the log names the client's pid, which may contain "777" (pid 23777).
  for (const char* v : {"31337", "4242", "777"}) EXPECT_FALSE(HasNumber(dump, v)) << dump;

  j = c.Ask(R"({"op":"result","auction":"a1"})");
  EXPECT_EQ(j["state"], "pending");
  EXPECT_EQ(ErrorCode(c.Ask(R"({"op":"submit","auction":"a1","values":[1,2,3]})")), "already_submitted");
  j = c.Ask(R"({"op":"status"})");
  EXPECT_EQ(j["version"], "9.9.9");
  EXPECT_EQ(j["peer"]["id"], "robot-01");
  EXPECT_EQ(c.Ask(R"({"op":"withdraw","auction":"a1"})")["state"], "withdrawn");
  EXPECT_EQ(ErrorCode(c.Ask(R"({"op":"result","auction":"a1"})")), "unknown_auction");
}

TEST_F(ApiServerTest, SocketModeIsSet) {
  StartServer();
  struct stat st {};
  ASSERT_EQ(::stat(config_.socket.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 07777, 0660u);
}

TEST_F(ApiServerTest, MalformedAndOversizedRequestsChangeNothing) {
  StartServer();
  Client c(config_.socket);
  EXPECT_EQ(ErrorCode(c.Ask("garbage")), "bad_request");
  EXPECT_EQ(ErrorCode(c.Ask("{\"op\":\"submit\",\"auction\":\"a1\",\"values\":[1,\"x\"]}")),
            "bad_request");
  EXPECT_EQ(ErrorCode(c.Ask("{\"op\":\"fly\"}")), "unknown_op");
  EXPECT_EQ(ErrorCode(c.Ask("{\"op\":\"submit\",\"auction\":\"a b\",\"values\":[1]}")),
            "bad_auction_id");
  // A line of exactly max_request_bytes (newline included) is fine; one byte more is not.
  std::string fits = R"({"op":"status","pad":")";
  fits += std::string(config_.max_request_bytes - 1 - fits.size() - 2, 'x') + "\"}";
  ASSERT_EQ(fits.size() + 1, config_.max_request_bytes);
  EXPECT_EQ(c.Ask(fits)["ok"], true);
  std::string big = R"({"op":"submit","auction":"big","values":[)";
  while (big.size() < 3 * config_.max_request_bytes) big += "1,";
  big += "1]}";
  EXPECT_EQ(ErrorCode(c.Ask(big)), "too_large");
  std::string one_more = fits;
  one_more.insert(one_more.size() - 2, "x");
  EXPECT_EQ(ErrorCode(c.Ask(one_more)), "too_large");
  // The connection survives and nothing was submitted.
  EXPECT_EQ(c.Ask(R"({"op":"status"})")["ok"], true);
  EXPECT_TRUE(service_.submits().empty());
  EXPECT_TRUE(log_.WaitFor({"request refused: too_large"}));
}

TEST_F(ApiServerTest, OutOfOrderRequestsGetErrorsAndChangeNothing) {
  StartServer();
  Client c(config_.socket);
  EXPECT_EQ(ErrorCode(c.Ask(R"({"op":"withdraw","auction":"a1"})")), "unknown_auction");
  EXPECT_EQ(ErrorCode(c.Ask(R"({"op":"result","auction":"a1","wait":5})")), "unknown_auction");
  EXPECT_TRUE(service_.submits().empty());
  EXPECT_EQ(c.Ask(R"({"op":"submit","auction":"a1","values":[4]})")["ok"], true);
  EXPECT_EQ(ErrorCode(c.Ask(R"({"op":"submit","auction":"a1","values":[5]})")), "already_submitted");
  ASSERT_EQ(service_.submits().size(), 1u);
  EXPECT_EQ(service_.submits()[0].values, std::vector<int64_t>{4});
}

TEST_F(ApiServerTest, ResponsesInOrderBehindAHeldResult) {
  StartServer();
  Client setup(config_.socket);
  ASSERT_EQ(setup.Ask(R"({"op":"submit","auction":"a1","values":[1]})")["ok"], true);
  Client c(config_.socket);
  // Both lines in one write: the status answer must come after the held result's.
  ASSERT_TRUE(c.Send("{\"op\":\"result\",\"auction\":\"a1\",\"wait\":0.3}\n{\"op\":\"status\"}\n"));
  const Json first = Json::parse(c.ReadLine(), nullptr, false);
  const Json second = Json::parse(c.ReadLine(), nullptr, false);
  EXPECT_EQ(first["state"], "pending");
  EXPECT_EQ(second["version"], "9.9.9");
}

TEST_F(ApiServerTest, HeldResultReleasedByFinalWithoutBlockingOthers) {
  StartServer();
  Client c(config_.socket);
  ASSERT_EQ(c.Ask(R"({"op":"submit","auction":"a1","values":[1,2]})")["ok"], true);
  ASSERT_TRUE(c.Send("{\"op\":\"result\",\"auction\":\"a1\",\"wait\":60}\n"));
  ASSERT_TRUE(WaitUntil([&] { return service_.waiters() == 1; }));
  // Others are served meanwhile.
  for (int i = 0; i < 5; ++i) {
    Client other(config_.socket);
    EXPECT_EQ(other.Ask(R"({"op":"status"})")["ok"], true);
  }
  const auto t0 = std::chrono::steady_clock::now();
  AuctionResult r;
  r.state = AuctionResult::State::kAssigned;
  r.task = 1;
  service_.Finalize("a1", r);
  const Json j = Json::parse(c.ReadLine(), nullptr, false);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(j["state"], "assigned");
  EXPECT_EQ(j["task"], 1);
  std::printf("held result answered %.2f ms after OnFinal fired\n", ms);
  // Already final: OnFinal answers at once.
  EXPECT_EQ(c.Ask(R"({"op":"result","auction":"a1","wait":60})")["state"], "assigned");
}

// watch (issue 26): every event on one connection until the client goes; with an auction, that
// auction's events until its result, then the connection takes requests again.
TEST_F(ApiServerTest, WatchStreamsEventsUntilTheClientGoes) {
  StartServer();
  Client w(config_.socket);
  Json j = w.Ask(R"({"op":"watch"})");
  EXPECT_EQ(j["ok"], true);
  EXPECT_EQ(j["watching"], true);
  EXPECT_EQ(j["api"], 1);
  ASSERT_TRUE(WaitUntil([&] { return service_.watchers() == 1; }));
  AuctionEvent started;
  started.kind = AuctionEvent::Kind::kStarted;
  started.auction = "a1";
  started.tasks = 3;
  started.attempt = 1;
  started.participants = {"robot-01", "robot-02", "robot-03"};
  service_.Emit(started);
  j = Json::parse(w.ReadLine(), nullptr, false);
  EXPECT_EQ(j["event"], "started");
  EXPECT_EQ(j["auction"], "a1");
  EXPECT_EQ(j["attempt"], 1);
  EXPECT_EQ(j["participants"].size(), 3u);
  AuctionEvent retried;
  retried.kind = AuctionEvent::Kind::kRetried;
  retried.auction = "a1";
  retried.attempt = 1;
  retried.reason = "aborted at step 40: robot-01 reports robot-03 lost";
  service_.Emit(retried);
  j = Json::parse(w.ReadLine(), nullptr, false);
  EXPECT_EQ(j["event"], "retried");
  EXPECT_EQ(j["reason"], retried.reason);
  AuctionResult r;
  r.state = AuctionResult::State::kAssigned;
  r.task = 2;
  r.attempts = 2;
  service_.Finalize("a1", r);
  j = Json::parse(w.ReadLine(), nullptr, false);
  EXPECT_EQ(j["event"], "result");
  EXPECT_EQ(j["state"], "assigned");
  EXPECT_EQ(j["task"], 2);
  EXPECT_EQ(j["attempts"], 2);
  w.Close();
  EXPECT_TRUE(WaitUntil([&] { return service_.watchers() == 0; }));
}

TEST_F(ApiServerTest, WatchOfOneAuctionEndsAfterItsResult) {
  StartServer();
  Client w(config_.socket);
  ASSERT_TRUE(w.Send("{\"op\":\"watch\",\"auction\":\"a2\"}\n{\"op\":\"status\"}\n"));
  Json j = Json::parse(w.ReadLine(), nullptr, false);
  EXPECT_EQ(j["watching"], true);
  EXPECT_EQ(j["auction"], "a2");
  ASSERT_TRUE(WaitUntil([&] { return service_.watchers() == 1; }));
  AuctionEvent other;
  other.kind = AuctionEvent::Kind::kSubmitted;
  other.auction = "a3";
  service_.Emit(other);  // not a2's: not sent
  AuctionResult r;
  r.state = AuctionResult::State::kAborted;
  r.reason = "withdrawn";
  service_.Finalize("a2", r);
  j = Json::parse(w.ReadLine(), nullptr, false);
  EXPECT_EQ(j["event"], "result");
  EXPECT_EQ(j["auction"], "a2");
  EXPECT_EQ(j["state"], "aborted");
  // The status request queued behind the watch is answered after it ended.
  j = Json::parse(w.ReadLine(), nullptr, false);
  EXPECT_EQ(j["version"], "9.9.9");
  EXPECT_TRUE(WaitUntil([&] { return service_.watchers() == 0; }));
  // Already final: the watch answers its result at once and ends.
  ASSERT_TRUE(w.Send("{\"op\":\"watch\",\"auction\":\"a2\"}\n"));
  EXPECT_EQ(Json::parse(w.ReadLine(), nullptr, false)["watching"], true);
  j = Json::parse(w.ReadLine(), nullptr, false);
  EXPECT_EQ(j["event"], "result");
  EXPECT_EQ(j["state"], "aborted");
  EXPECT_EQ(w.Ask(R"({"op":"status"})")["version"], "9.9.9");
  EXPECT_EQ(ErrorCode(w.Ask(R"({"op":"watch","auction":"bad id"})")), "bad_auction_id");
}

TEST_F(ApiServerTest, HeldResultTimesOutAsPending) {
  StartServer();
  Client c(config_.socket);
  ASSERT_EQ(c.Ask(R"({"op":"submit","auction":"a1","values":[1]})")["ok"], true);
  const auto t0 = std::chrono::steady_clock::now();
  const Json j = c.Ask(R"({"op":"result","auction":"a1","wait":0.2})");
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_EQ(j["state"], "pending");
  EXPECT_GE(waited, 200ms);
  EXPECT_TRUE(WaitUntil([&] { return service_.waiters() == 0; }));
  EXPECT_EQ(service_.cancelled(), 1);
}

TEST_F(ApiServerTest, ClientThatDisconnectsWhileHeldIsForgotten) {
  StartServer();
  {
    Client c(config_.socket);
    ASSERT_EQ(c.Ask(R"({"op":"submit","auction":"a1","values":[1]})")["ok"], true);
    ASSERT_TRUE(c.Send("{\"op\":\"result\",\"auction\":\"a1\",\"wait\":600}\n"));
    ASSERT_TRUE(WaitUntil([&] { return service_.waiters() == 1; }));
  }
  EXPECT_TRUE(WaitUntil([&] { return service_.waiters() == 0 && server_->connections() == 0; }));
  EXPECT_EQ(service_.cancelled(), 1);
  // Finalizing later is harmless.
  AuctionResult r;
  r.state = AuctionResult::State::kUnassigned;
  service_.Finalize("a1", r);
  Client after(config_.socket);
  EXPECT_EQ(after.Ask(R"({"op":"result","auction":"a1"})")["state"], "unassigned");
}

TEST_F(ApiServerTest, HalfClosedClientStillGetsItsAnswers) {
  StartServer();
  Client c(config_.socket);
  ASSERT_TRUE(c.Send("{\"op\":\"status\"}\n{\"op\":\"status\"}"));  // the last without newline
  c.ShutdownWrite();
  EXPECT_EQ(Json::parse(c.ReadLine(), nullptr, false)["ok"], true);
  EXPECT_EQ(Json::parse(c.ReadLine(), nullptr, false)["ok"], true);
  EXPECT_TRUE(c.AtEof());
}

TEST_F(ApiServerTest, ManyClientsAtOnce) {
  config_.max_clients = 64;
  StartServer();
  constexpr int kClients = 32, kRequests = 20;
  std::vector<std::thread> threads;
  std::atomic<int> answered{0};
  for (int t = 0; t < kClients; ++t) {
    threads.emplace_back([&, t] {
      Client c(config_.socket);
      const std::string id = "c" + std::to_string(t);
      if (c.Ask(R"({"op":"submit","auction":")" + id + R"(","values":[1,2,3]})")["ok"] == true) {
        ++answered;
      }
      for (int i = 0; i < kRequests; ++i) {
        const Json j = c.Ask(i % 2 ? R"({"op":"status"})" : R"({"op":"result","auction":")" + id + "\"}");
        if (j.is_object() && j["ok"] == true) ++answered;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(answered.load(), kClients * (kRequests + 1));
  EXPECT_EQ(service_.submits().size(), static_cast<size_t>(kClients));
}

TEST_F(ApiServerTest, TooManyClientsGetBusy) {
  config_.max_clients = 2;
  config_.max_clients_per_uid = 2;  // every test client has this process's uid
  StartServer();
  Client a(config_.socket), b(config_.socket);
  ASSERT_EQ(a.Ask(R"({"op":"status"})")["ok"], true);
  ASSERT_EQ(b.Ask(R"({"op":"status"})")["ok"], true);
  Client c(config_.socket);
  const Json j = Json::parse(c.ReadLine(), nullptr, false);
  EXPECT_EQ(ErrorCode(j), "busy");
  EXPECT_TRUE(c.AtEof());
  a.Close();
  ASSERT_TRUE(WaitUntil([&] { return server_->connections() == 1; }));
  Client d(config_.socket);
  EXPECT_EQ(d.Ask(R"({"op":"status"})")["ok"], true);
}

// Issue 23: idle clients could hold every slot for as long as they liked.
TEST_F(ApiServerTest, IdleConnectionsTimeOutAndANewClientIsServed) {
  config_.max_clients = 2;
  config_.max_clients_per_uid = 2;
  config_.idle_timeout = 300ms;
  StartServer();
  const auto t0 = std::chrono::steady_clock::now();
  Client a(config_.socket), b(config_.socket);
  ASSERT_TRUE(WaitUntil([&] { return server_->connections() == 2; }));
  {
    Client c(config_.socket);  // every slot is taken by the idle two
    EXPECT_EQ(ErrorCode(Json::parse(c.ReadLine(), nullptr, false)), "busy");
  }
  for (Client* idle : {&a, &b}) {
    const Json j = Json::parse(idle->ReadLine(), nullptr, false);
    EXPECT_EQ(ErrorCode(j), "timeout") << j;
    EXPECT_NE(j["error"].value("message", "").find("idle for 300 ms"), std::string::npos) << j;
    EXPECT_TRUE(idle->AtEof());
  }
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 300ms);
  ASSERT_TRUE(WaitUntil([&] { return server_->connections() == 0; }));
  EXPECT_TRUE(log_.WaitFor({"connection closed: idle for 300 ms (no request)",
                            "pid " + std::to_string(::getpid())}));
  // A connection that keeps asking is not idle, however long it lives.
  Client d(config_.socket);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(d.Ask(R"({"op":"status"})")["ok"], true) << i;
    std::this_thread::sleep_for(150ms);
  }
}

TEST_F(ApiServerTest, PartialLineTimesOut) {
  config_.line_timeout = 200ms;
  config_.idle_timeout = 30s;
  StartServer();
  Client c(config_.socket);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(c.Send(R"({"op":"sta)"));
  std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(c.Send("t"));  // trickling bytes does not extend the line's deadline
  const Json j = Json::parse(c.ReadLine(), nullptr, false);
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_EQ(ErrorCode(j), "timeout") << j;
  EXPECT_NE(j["error"].value("message", "").find("request line not finished within 200 ms"),
            std::string::npos)
      << j;
  EXPECT_TRUE(c.AtEof());
  EXPECT_GE(waited, 200ms);
  EXPECT_LT(waited, 5s);
  EXPECT_TRUE(log_.WaitFor({"connection closed: request line not finished within 200 ms"}));
  EXPECT_TRUE(WaitUntil([&] { return server_->connections() == 0; }));
}

TEST_F(ApiServerTest, HeldResultIsNotCutByTheIdleDeadline) {
  config_.idle_timeout = 200ms;
  StartServer();
  Client c(config_.socket);
  ASSERT_EQ(c.Ask(R"({"op":"submit","auction":"a1","values":[1]})")["ok"], true);
  // Times out as pending after 0.8 s: four idle deadlines later, and still open.
  EXPECT_EQ(c.Ask(R"({"op":"result","auction":"a1","wait":0.8})")["state"], "pending");
  EXPECT_EQ(c.Ask(R"({"op":"status"})")["ok"], true);
  // Released by the auction's end after 0.7 s.
  ASSERT_TRUE(c.Send("{\"op\":\"result\",\"auction\":\"a1\",\"wait\":60}\n"));
  ASSERT_TRUE(WaitUntil([&] { return service_.waiters() == 1; }));
  std::this_thread::sleep_for(700ms);
  AuctionResult r;
  r.state = AuctionResult::State::kAssigned;
  r.task = 0;
  service_.Finalize("a1", r);
  EXPECT_EQ(Json::parse(c.ReadLine(), nullptr, false)["state"], "assigned");
  EXPECT_EQ(c.Ask(R"({"op":"status"})")["ok"], true);
  EXPECT_EQ(log_.Dump().find("connection closed"), std::string::npos) << log_.Dump();
  // Idle once nothing is held: closed by the deadline.
  EXPECT_EQ(ErrorCode(Json::parse(c.ReadLine(), nullptr, false)), "timeout");
}

TEST_F(ApiServerTest, PerUidCapRefusesBeyondItsShare) {
  config_.max_clients = 8;
  config_.max_clients_per_uid = 3;
  StartServer();
  std::vector<std::unique_ptr<Client>> held;
  for (int i = 0; i < 3; ++i) {
    held.push_back(std::make_unique<Client>(config_.socket));
    ASSERT_EQ(held.back()->Ask(R"({"op":"status"})")["ok"], true) << i;
  }
  Client over(config_.socket);  // the fourth of this uid, with 5 of 8 slots free
  const Json j = Json::parse(over.ReadLine(), nullptr, false);
  EXPECT_EQ(ErrorCode(j), "busy") << j;
  EXPECT_NE(j["error"].value("message", "").find("uid " + std::to_string(::getuid())),
            std::string::npos)
      << j;
  EXPECT_TRUE(over.AtEof());
  EXPECT_EQ(server_->connections(), 3u);
  EXPECT_TRUE(log_.WaitFor({"refused: busy (3 connections of uid " + std::to_string(::getuid()),
                            "per-uid cap"}));
  held[0]->Close();
  ASSERT_TRUE(WaitUntil([&] { return server_->connections() == 2; }));
  Client again(config_.socket);
  EXPECT_EQ(again.Ask(R"({"op":"status"})")["ok"], true);
}

TEST(ApiConfigTest, PerUidCapDefaultsToHalfOfMaxClients) {
  ApiConfig c;
  EXPECT_EQ(c.PerUidCap(), 32);  // of the default 64
  c.max_clients = 8;
  EXPECT_EQ(c.PerUidCap(), 4);
  c.max_clients = 1;
  EXPECT_EQ(c.PerUidCap(), 1);
  c.max_clients = 8;
  c.max_clients_per_uid = 100;
  EXPECT_EQ(c.PerUidCap(), 8);
  c.max_clients_per_uid = 2;
  EXPECT_EQ(c.PerUidCap(), 2);
}

TEST_F(ApiServerTest, RefusalLogIsRateLimited) {
  config_.max_clients = 8;
  config_.max_clients_per_uid = 1;
  config_.refusal_log_interval = 1500ms;
  StartServer();
  Client a(config_.socket);
  ASSERT_EQ(a.Ask(R"({"op":"status"})")["ok"], true);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 5; ++i) {
    Client refused(config_.socket);
    EXPECT_EQ(ErrorCode(Json::parse(refused.ReadLine(), nullptr, false)), "busy") << i;
  }
  const auto count = [&](const std::string& needle) {
    int n = 0;
    for (const auto& line : log_.sink->last_formatted()) {
      n += line.find(needle) != std::string::npos;
    }
    return n;
  };
  if (std::chrono::steady_clock::now() - t0 < 1s) {  // still inside the first interval
    EXPECT_EQ(count("refused"), 1) << log_.Dump();
  }
  EXPECT_TRUE(log_.WaitFor({"4 more connections refused in the last 1500 ms",
                            "0 over max_clients, 4 over the per-uid cap"}));
  EXPECT_EQ(count("refused: busy"), 2) << log_.Dump();  // the first, and the last named
}

TEST_F(ApiServerTest, StaleSocketIsReplacedLiveOneAndOtherFilesAreNot) {
  {  // a socket file nobody listens on (a crashed daemon's)
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", config_.socket.c_str());
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
    ::close(fd);
  }
  StartServer();
  EXPECT_TRUE(log_.WaitFor({"removed stale socket"}));
  auto second = ApiServer::Bind(io_, service_, config_, "x", log_.logger);
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.status().message().find("in use"), std::string::npos) << second.status().message();
  Client c(config_.socket);  // the first still serves
  EXPECT_EQ(c.Ask(R"({"op":"status"})")["ok"], true);

  ApiConfig plain = config_;
  plain.socket = dir_ + "/plain";
  { std::FILE* f = std::fopen(plain.socket.c_str(), "w"); ASSERT_NE(f, nullptr); std::fclose(f); }
  auto third = ApiServer::Bind(io_, service_, plain, "x", log_.logger);
  ASSERT_FALSE(third.ok());
  EXPECT_NE(third.status().message().find("not a socket"), std::string::npos);
  ::unlink(plain.socket.c_str());

  ApiConfig nogroup = config_;
  nogroup.socket = dir_ + "/g.sock";
  nogroup.group = "no-such-group-privauctiond";
  auto fourth = ApiServer::Bind(io_, service_, nogroup, "x", log_.logger);
  ASSERT_FALSE(fourth.ok());
  EXPECT_NE(fourth.status().message().find("no such group"), std::string::npos);
  struct stat st {};
  EXPECT_NE(::stat(nogroup.socket.c_str(), &st), 0);  // nothing left behind
}

TEST_F(ApiServerTest, StopRemovesTheSocketFile) {
  StartServer();
  server_->Stop();
  struct stat st {};
  EXPECT_NE(::stat(config_.socket.c_str(), &st), 0);
}

TEST_F(ApiServerTest, AdoptsAPassedSocket) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", config_.socket.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  ASSERT_EQ(::listen(fd, 16), 0);
  auto s = ApiServer::Adopt(io_, service_, fd, config_, "9.9.9", log_.logger);
  ASSERT_TRUE(s.ok()) << s.status().message();
  server_ = std::move(s).value();
  server_->Start();
  EXPECT_EQ(server_->path(), config_.socket);
  Client c(config_.socket);
  EXPECT_EQ(c.Ask(R"({"op":"status"})")["version"], "9.9.9");
}

// In a child (fd 3 and the environment are the child's own): a listening socket at fd 3 with
// LISTEN_PID/LISTEN_FDS set is found; a datagram socket there is refused.
TEST_F(ApiServerTest, ActivatedSocketFromSystemd) {
  EXPECT_FALSE(ActivatedApiSocket().value().has_value());  // nothing passed to this process
  for (const bool listening : {true, false}) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const int fd = ::socket(AF_UNIX, listening ? SOCK_STREAM : SOCK_DGRAM, 0);
      if (listening) {
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s/act.sock", dir_.c_str());
        ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
        ::listen(fd, 4);
      }
      ::dup2(fd, 3);
      ::setenv("LISTEN_PID", std::to_string(::getpid()).c_str(), 1);
      ::setenv("LISTEN_FDS", "1", 1);
      auto r = ActivatedApiSocket();
      const bool ok = listening ? (r.ok() && r.value() == 3) : !r.ok();
      const bool unset = std::getenv("LISTEN_FDS") == nullptr;
      ::_exit(ok && unset ? 0 : 1);
    }
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "listening=" << listening;
  }
  ::unlink((dir_ + "/act.sock").c_str());
}

// Runs `connect` as uid 65534 with primary group `gid` and no supplementary groups; returns
// the child's connect() errno (0: connected).
int ConnectAs(const std::string& path, gid_t gid) {
  int pipefd[2];
  if (::pipe(pipefd) != 0) return -1;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(pipefd[0]);
    int result = -1;
    if (::setgroups(0, nullptr) == 0 && ::setgid(gid) == 0 && ::setuid(65534) == 0) {
      const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
      sockaddr_un addr{};
      addr.sun_family = AF_UNIX;
      std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", path.c_str());
      result = ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 ? 0 : errno;
    }
    (void)!::write(pipefd[1], &result, sizeof(result));
    ::_exit(0);
  }
  ::close(pipefd[1]);
  int result = -2;
  if (::read(pipefd[0], &result, sizeof(result)) != sizeof(result)) result = -3;
  ::close(pipefd[0]);
  ::waitpid(pid, nullptr, 0);
  return result;
}

TEST_F(ApiServerTest, UserOutsideTheSocketsGroupCannotConnect) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to drop privileges to uid 65534";
  const struct group* root_group = ::getgrgid(0);
  ASSERT_NE(root_group, nullptr);
  config_.group = root_group->gr_name;  // by name, as the configuration gives it
  StartServer();
  struct stat st {};
  ASSERT_EQ(::stat(config_.socket.c_str(), &st), 0);
  EXPECT_EQ(st.st_gid, 0u);
  // uid 65534 outside group 0: refused by the file mode (root would pass any mode).
  EXPECT_EQ(ConnectAs(config_.socket, 65534), EACCES);
  // The same uid inside the group connects: the refusal above is the group's doing.
  EXPECT_EQ(ConnectAs(config_.socket, 0), 0);
}

}  // namespace
}  // namespace privauctiond
