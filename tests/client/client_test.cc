// libprivauction-client alone (privauction/client.h): the ride-share valuation (the same values
// as the Python module's, tests/python/test_privauction.py), and the protocol against a
// scripted stand-in for the daemon on a Unix socket: typed errors, the version check, a closed
// connection, a watch of one auction. Against real daemons: fleet.cpp_client.
#include "privauction/client.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace privauction::client {
namespace {

using nlohmann::json;

TEST(RideShareRow, NearerIsHigherAndEveryValueIsInRange) {
  EXPECT_EQ(RideShareRow({0, 0}, {{0, 0}, {30, 40}, {300, 400}, {60, 80}}, 8, 100),
            (std::vector<int64_t>{127, 64, 0, 0}));
  std::vector<Point> rides;
  for (int x = 0; x < 200; x += 7) rides.push_back({static_cast<double>(x), 7});
  for (int bits : {2, 12, 16, 40}) {
    const std::vector<int64_t> row = RideShareRow({0, 7}, rides, bits, 150);
    ASSERT_EQ(row.size(), rides.size());
    for (size_t i = 0; i < row.size(); ++i) {
      EXPECT_GE(row[i], 0);
      EXPECT_LT(row[i], int64_t{1} << (bits - 1));
      if (i > 0) {
        EXPECT_LE(row[i], row[i - 1]);  // ever farther away
      }
    }
  }
  EXPECT_THROW(RideShareRow({0, 0}, {{1, 1}}, 1, 100), std::invalid_argument);
  EXPECT_THROW(RideShareRow({0, 0}, {{1, 1}}, 8, 0), std::invalid_argument);
}

// Serves one connection: for each request line read, the next scripted reply lines.
class Scripted {
 public:
  explicit Scripted(std::vector<std::vector<std::string>> replies) : replies_(std::move(replies)) {
    char tmpl[] = "/tmp/privauction-client-XXXXXX";
    EXPECT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    path_ = dir_ + "/api.sock";
    fd_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", path_.c_str());
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
    EXPECT_EQ(::listen(fd_, 1), 0);
    thread_ = std::thread([this] { Serve(); });
  }
  ~Scripted() {
    Finish();
    ::close(fd_);
    ::unlink(path_.c_str());
    ::rmdir(dir_.c_str());
  }
  const std::string& path() const { return path_; }
  // Waits for the stand-in to finish its script (the client must have closed or read every
  // reply) and returns the requests it read.
  std::vector<json> Finish() {
    if (thread_.joinable()) thread_.join();
    return requests_;
  }

 private:
  void Serve() {
    const int c = ::accept(fd_, nullptr, nullptr);
    if (c < 0) return;
    timeval tv{10, 0};
    ::setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
    std::string buf;
    for (const auto& lines : replies_) {
      size_t nl;
      while ((nl = buf.find('\n')) == std::string::npos) {
        char chunk[4096];
        const ssize_t n = ::recv(c, chunk, sizeof(chunk), 0);
        if (n <= 0) {
          ::close(c);
          return;
        }
        buf.append(chunk, static_cast<size_t>(n));
      }
      requests_.push_back(json::parse(buf.substr(0, nl)));
      buf.erase(0, nl + 1);
      for (const std::string& l : lines) (void)!::send(c, l.data(), l.size(), MSG_NOSIGNAL);
    }
    ::close(c);
  }

  std::vector<std::vector<std::string>> replies_;
  std::vector<json> requests_;
  std::string dir_, path_;
  int fd_ = -1;
  std::thread thread_;
};

TEST(Client, SubmitAndResult) {
  std::vector<json> requests;
  {
    Scripted s({{R"({"ok":true,"api":1,"auction":"a1","state":"accepted"})" "\n"},
                {R"({"ok":true,"api":1,"auction":"a1","state":"assigned","task":2,)"
                 R"("task_name":"r3","participants":["robot-01","robot-02"],"attempts":1})" "\n"}});
    Client c(s.path(), std::chrono::seconds(5));
    c.Submit("a1", {5, -3, 9}, {{"r1", "r2", "r3"}, 8});
    const Result r = c.GetResult("a1", std::chrono::seconds(1));
    EXPECT_EQ(r.state, "assigned");
    EXPECT_EQ(r.task, 2);
    EXPECT_EQ(r.task_name, "r3");
    EXPECT_EQ(r.attempts, 1);
    EXPECT_TRUE(r.final());
    c.Close();
    requests = s.Finish();
  }
  ASSERT_EQ(requests.size(), 2u);
  EXPECT_EQ(requests[0], json::parse(R"({"op":"submit","auction":"a1","values":[5,-3,9],)"
                                     R"("tasks":["r1","r2","r3"],"value_bits":8})"));
  EXPECT_EQ(requests[1]["op"], "result");
  EXPECT_EQ(requests[1]["wait"], 1.0);
}

TEST(Client, ErrorsAreTypedAndAnotherApiVersionIsRefused) {
  {
    Scripted s({{R"({"ok":false,"api":1,"error":{"code":"out_of_range","message":"value 2 of 3"}})"
                 "\n"}});
    Client c(s.path(), std::chrono::seconds(5));
    try {
      c.Submit("a1", {1, 2, 3});
      ADD_FAILURE() << "no error";
    } catch (const ApiError& e) {
      EXPECT_EQ(e.code(), "out_of_range");
      EXPECT_EQ(std::string(e.what()).find("1, 2, 3"), std::string::npos);
    }
    c.Close();
  }
  {
    Scripted s({{R"({"ok":true,"api":2,"peer":{"id":"robot-01"}})" "\n"}});
    Client c(s.path(), std::chrono::seconds(5));
    try {
      c.Status();
      ADD_FAILURE() << "API 2 accepted";
    } catch (const ApiError& e) {
      EXPECT_EQ(e.code(), "unsupported_api");
      EXPECT_NE(e.message().find("speaks API 2"), std::string::npos) << e.message();
    }
    c.Close();
  }
  {
    Scripted s(std::vector<std::vector<std::string>>(1));  // reads, answers nothing, closes
    Client c(s.path(), std::chrono::seconds(5));
    EXPECT_THROW(c.Status(), DaemonUnavailable);
    c.Close();
  }
  EXPECT_THROW(Client("/nonexistent/api.sock").Status(), DaemonUnavailable);
}

TEST(Client, AWatchOfOneAuctionEndsAfterItsResult) {
  std::vector<std::string> kinds;
  std::optional<Result> result;
  {
    Scripted s({{R"({"ok":true,"api":1,"watching":true,"auction":"a1"})" "\n",
                 R"({"ok":true,"api":1,"event":"started","auction":"a1","tasks":3,"attempt":1,)"
                 R"("participants":["robot-01","robot-02","robot-03"]})" "\n",
                 R"({"ok":true,"api":1,"event":"retried","auction":"a1","attempt":1,)"
                 R"("reason":"aborted at step 9: robot-01 reports robot-03 lost"})" "\n",
                 R"({"ok":true,"api":1,"event":"result","auction":"a1","state":"unassigned",)"
                 R"("task":null,"attempts":2})" "\n"}});
    Client c(s.path(), std::chrono::seconds(5));
    c.Watch("a1", [&](const Event& e) {
      kinds.push_back(e.kind);
      if (e.kind == "started") {
        EXPECT_EQ(e.participants.size(), 3u);
      }
      if (e.kind == "retried") {
        EXPECT_EQ(e.attempt, 1);
      }
      if (e.result) result = e.result;
      return true;
    }, std::chrono::seconds(5));
    c.Close();
  }
  EXPECT_EQ(kinds, (std::vector<std::string>{"started", "retried", "result"}));
  ASSERT_TRUE(result.has_value());
  EXPECT_EQ(result->state, "unassigned");
  EXPECT_EQ(result->attempts, 2);
  EXPECT_FALSE(result->task.has_value());
}

}  // namespace
}  // namespace privauction::client
