// libprivauction-client: a client of privauctiond's local API (doc/api.md) for C++ robot
// software. One JSON request line out, one JSON response line back, on the daemon's Unix socket
// (/run/privauctiond/api.sock); a watch streams event lines.
//
//   privauction::client::Client c;                     // $PRIVAUCTIOND_SOCKET or the default
//   c.Submit("a17", {48, 74, 47}, {.tasks = {"r1", "r2", "r3"}});
//   privauction::client::Result r = c.GetResult("a17", std::chrono::seconds(120));
//   if (r.state == "assigned") use(*r.task);
//
// Errors are exceptions, all derived from client::Error: DaemonUnavailable (cannot connect, the
// daemon closed the connection; Timeout when no answer came in time), ProtocolError (a response
// that is not one JSON object of API version 1, or too long), ApiError (an error response: its
// code() is the API's error code, e.g. "out_of_range"; a response of another API version is an
// ApiError with code "unsupported_api" too).
//
// Secrets: a submit's values are sent and the encoded request is wiped after sending; no
// exception message holds a value or a response's bytes.
//
// Threading: a Client (a Connection) is used by one thread at a time. pkg-config:
// privauction-client.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace privauction::client {

inline constexpr int kApiVersion = 1;
inline constexpr const char* kDefaultSocket = "/run/privauctiond/api.sock";
inline constexpr size_t kMaxResponseBytes = 4 << 20;

// $PRIVAUCTIOND_SOCKET if set, else kDefaultSocket.
std::string DefaultSocket();

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
class DaemonUnavailable : public Error {
 public:
  using Error::Error;
};
class Timeout : public DaemonUnavailable {
 public:
  using DaemonUnavailable::DaemonUnavailable;
};
class ProtocolError : public Error {
 public:
  using Error::Error;
};
class ApiError : public Error {
 public:
  ApiError(std::string code, std::string message);
  const std::string& code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  std::string code_, message_;
};

// The low level: one connection, JSON in and out (what privauctionctl uses).
class Connection {
 public:
  // Connects to `path`. std::invalid_argument if the path does not fit a Unix socket address;
  // DaemonUnavailable with the reason and a hint if nothing accepts there.
  static Connection Open(const std::string& path);

  Connection(Connection&& other) noexcept;
  Connection& operator=(Connection&& other) noexcept;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection();

  // Sends `request` as one line and returns the next response line, parsed, waiting at most
  // `timeout` in all. An error response ("ok": false) is returned, not thrown.
  nlohmann::json Call(const nlohmann::json& request, std::chrono::milliseconds timeout);
  // The next line (a watch's events), waiting at most `timeout`.
  nlohmann::json Next(std::chrono::milliseconds timeout);
  const std::string& path() const { return path_; }

 private:
  Connection(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  void SendLine(std::string& line, std::chrono::steady_clock::time_point deadline);
  std::string ReadLine(std::chrono::steady_clock::time_point deadline);
  nlohmann::json NextUntil(std::chrono::steady_clock::time_point deadline);

  int fd_ = -1;
  std::string path_;
  std::string buffer_;
};

// This robot's result of one auction (doc/api.md, "Result object").
struct Result {
  std::string auction;
  std::string state;  // pending | assigned | unassigned | aborted | missed
  std::optional<int> task;
  std::string task_name;
  std::string reason;  // aborted, missed
  std::vector<std::string> participants;
  int attempts = 0;
  bool final() const { return state != "pending"; }
};

// One event of a watch (doc/api.md, "Watch").
struct Event {
  std::string kind;  // submitted | started | retried | result
  std::string auction;
  int tasks = 0;
  int attempt = 0;
  std::vector<std::string> participants;
  std::string reason;            // retried
  std::optional<Result> result;  // result
};

struct SubmitOptions {
  std::vector<std::string> tasks;  // empty: unnamed; else one name per value
  std::optional<int> value_bits;   // the auction's range; none: the fleet's
};

// The high level: typed requests over one Connection (opened at the first request).
class Client {
 public:
  explicit Client(std::string socket_path = DefaultSocket(),
                  std::chrono::milliseconds timeout = std::chrono::seconds(30));

  void Submit(const std::string& auction, const std::vector<int64_t>& values,
              const SubmitOptions& options = {});
  void Withdraw(const std::string& auction);
  // With `wait`, up to that long for the auction to be final.
  Result GetResult(const std::string& auction,
                   std::chrono::milliseconds wait = std::chrono::milliseconds(0));
  nlohmann::json Status();
  // Watches (all auctions, or one until its result) and calls `on_event` for each event until
  // it returns false, the watched auction's result came, or `per_event` passes without one
  // (Timeout). The connection carries nothing else meanwhile.
  void Watch(const std::optional<std::string>& auction,
             const std::function<bool(const Event&)>& on_event,
             std::chrono::milliseconds per_event = std::chrono::hours(24));
  void Close() { connection_.reset(); }

 private:
  nlohmann::json Call(const nlohmann::json& request, std::chrono::milliseconds timeout);

  std::string path_;
  std::chrono::milliseconds timeout_;
  std::optional<Connection> connection_;
};

Result ResultFrom(const nlohmann::json& response);
Event EventFrom(const nlohmann::json& event);

// The ride-share valuation of the paper's case (the same as the Python module's): one value per
// ride, round((2^(b-1) - 1) * (1 - d / max_distance)) for the Euclidean distance d from `robot`
// to the ride's pick-up point (d beyond max_distance counts as max_distance), so every value
// lies in [0, 2^(b-1)) inside the auction's range for value_bits b. std::invalid_argument for
// value_bits outside 2..40 or max_distance <= 0.
struct Point {
  double x = 0, y = 0;
};
std::vector<int64_t> RideShareRow(Point robot, const std::vector<Point>& rides, int value_bits,
                                  double max_distance);

}  // namespace privauction::client
