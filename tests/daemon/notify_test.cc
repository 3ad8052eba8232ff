// sd_notify through a NOTIFY_SOCKET the test owns: READY=1, STATUS=, STOPPING=1, RELOADING=1,
// ERRNO= and watchdog pings at half of WATCHDOG_USEC.
#include "privauctiond/notify.h"

#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/executor_work_guard.hpp>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "privauction/testkit/captured_log.h"

namespace privauctiond {
namespace {

using namespace std::chrono_literals;

class NotifyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/privauctiond-notify-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    path_ = dir_ + "/notify.sock";
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", path_.c_str());
    ASSERT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
    timeval tv{0, 200000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    ::setenv("NOTIFY_SOCKET", path_.c_str(), 1);
  }
  void TearDown() override {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
    ::close(fd_);
    ::unlink(path_.c_str());
    ::rmdir(dir_.c_str());
  }
  // Every datagram that arrives within `limit` (stops early after 200 ms of silence).
  std::vector<std::string> Received(std::chrono::milliseconds limit = 1000ms) {
    std::vector<std::string> out;
    const auto until = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < until) {
      char buf[4096];
      const ssize_t n = ::recv(fd_, buf, sizeof(buf), 0);
      if (n < 0) break;
      out.emplace_back(buf, static_cast<size_t>(n));
    }
    return out;
  }

  std::string dir_, path_;
  int fd_ = -1;
  boost::asio::io_context io_;
  privauction::testkit::CapturedLog log_;
};

TEST_F(NotifyTest, StatesAreSent) {
  Notifier n(io_, log_.logger);
  EXPECT_TRUE(n.Ready());
  EXPECT_TRUE(n.Status("3/3 peers linked"));
  EXPECT_FALSE(n.Status("3/3 peers linked"));  // unchanged: not resent
  EXPECT_TRUE(n.Status("2/3 peers linked; auction a7: waiting for robot-03"));
  EXPECT_TRUE(n.Reloading());
  EXPECT_TRUE(n.Stopping());
  EXPECT_TRUE(n.Fatal("cannot bind the API socket", 13));
  EXPECT_EQ(Received(), (std::vector<std::string>{
                            "READY=1", "STATUS=3/3 peers linked",
                            "STATUS=2/3 peers linked; auction a7: waiting for robot-03",
                            "RELOADING=1", "STOPPING=1",
                            "STATUS=cannot bind the API socket\nERRNO=13"}));
}

TEST_F(NotifyTest, NothingWithoutNotifySocket) {
  ::unsetenv("NOTIFY_SOCKET");
  Notifier n(io_, log_.logger);
  EXPECT_FALSE(n.Ready());
  EXPECT_FALSE(n.StartWatchdog());
  EXPECT_TRUE(Received(300ms).empty());
}

TEST_F(NotifyTest, WatchdogPingsAtHalfTheInterval) {
  ::setenv("WATCHDOG_USEC", "200000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  ASSERT_EQ(Notifier::WatchdogInterval(), std::chrono::microseconds(200000));
  auto work = boost::asio::make_work_guard(io_);
  std::thread io_thread([this] { io_.run(); });
  {
    Notifier n(io_, log_.logger);
    ASSERT_TRUE(n.StartWatchdog());
    const auto t0 = std::chrono::steady_clock::now();
    int pings = 0;
    while (pings < 4 && std::chrono::steady_clock::now() - t0 < 5s) {
      for (const auto& m : Received(300ms)) pings += m == "WATCHDOG=1";
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_GE(pings, 4);
    std::printf("%d watchdog pings in %.0f ms (period 100 ms)\n", pings, ms);
    n.StopWatchdog();
  }
  Received(300ms);  // drain
  EXPECT_TRUE(Received(400ms).empty()) << "pings after StopWatchdog";
  work.reset();
  io_.stop();
  io_thread.join();
}

TEST(SystemdStatusLineTest, LinksAndAuctions) {
  ServiceStatus s;
  s.peers = {{"robot-02", PeerRole::kRobot, true, ""}, {"helper-01", PeerRole::kHelper, false, ""}};
  EXPECT_EQ(SystemdStatusLine(s), "1/2 peers linked; idle");
  auto summary = [](std::string id, std::vector<std::string> not_ready) {
    AuctionSummary a;
    a.id = std::move(id);
    a.tasks = 3;
    a.not_ready = std::move(not_ready);
    return a;
  };
  s.waiting.push_back(summary("a17", {"robot-02", "robot-03"}));
  EXPECT_EQ(SystemdStatusLine(s), "1/2 peers linked; auction a17: waiting for robot-02, robot-03");
  s.waiting.push_back(summary("a18", {"robot-02"}));
  EXPECT_EQ(SystemdStatusLine(s),
            "1/2 peers linked; auction a17: waiting for robot-02, robot-03 (+1 more)");
  s.running = summary("a16", {});
  EXPECT_EQ(SystemdStatusLine(s), "1/2 peers linked; auction a16 running (+2 more)");
}

TEST_F(NotifyTest, NoWatchdogForAnotherPid) {
  ::setenv("WATCHDOG_USEC", "200000", 1);
  ::setenv("WATCHDOG_PID", "1", 1);
  EXPECT_FALSE(Notifier::WatchdogInterval().has_value());
}

}  // namespace
}  // namespace privauctiond
