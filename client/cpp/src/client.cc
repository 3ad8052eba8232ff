// libprivauction-client (privauction/client.h).
#include "privauction/client.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <utility>

namespace privauction::client {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

std::string Hint(int err) {
  if (err == EACCES || err == EPERM) return " (is this user in the daemon's [api] group?)";
  return " (is privauctiond running?)";
}

int MillisLeft(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  if (left.count() <= 0) return 0;
  return left.count() > 1 << 30 ? 1 << 30 : static_cast<int>(left.count());
}

// Waits until fd is ready for `events`; Timeout (saying `what`) at the deadline.
void WaitFor(int fd, short events, Clock::time_point deadline, const std::string& what) {
  for (;;) {
    pollfd p{fd, events, 0};
    const int n = poll(&p, 1, MillisLeft(deadline));
    if (n > 0) return;
    if (n == 0) throw Timeout(what);
    if (errno != EINTR) throw DaemonUnavailable(what + ": " + std::strerror(errno));
  }
}

void Wipe(std::string& s) {
  if (!s.empty()) explicit_bzero(s.data(), s.size());
  s.clear();
}

std::vector<std::string> Strings(const json& j, const char* key) {
  std::vector<std::string> out;
  if (const auto it = j.find(key); it != j.end() && it->is_array()) {
    for (const auto& v : *it) out.push_back(v.is_string() ? v.get<std::string>() : "?");
  }
  return out;
}

int Int(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number_integer() ? it->get<int>() : 0;
}

std::string Str(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

}  // namespace

std::string DefaultSocket() {
  const char* env = std::getenv("PRIVAUCTIOND_SOCKET");
  return env != nullptr && *env != '\0' ? env : kDefaultSocket;
}

ApiError::ApiError(std::string code, std::string message)
    : Error(code + ": " + message), code_(std::move(code)), message_(std::move(message)) {}

// ---------------------------------------------------------------- Connection

Connection Connection::Open(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    throw std::invalid_argument("socket path must have 1 to " +
                                std::to_string(sizeof(addr.sun_path) - 1) + " bytes: " + path);
  }
  std::memcpy(addr.sun_path, path.data(), path.size());
  const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw DaemonUnavailable(std::string("cannot create a socket: ") + std::strerror(errno));
  int rc;
  do {
    rc = connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr));
  } while (rc != 0 && errno == EINTR);
  if (rc != 0) {
    const int err = errno;
    close(fd);
    throw DaemonUnavailable("cannot connect to " + path + ": " + std::strerror(err) + Hint(err));
  }
  return Connection(fd, path);
}

Connection::Connection(Connection&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      path_(std::move(other.path_)),
      buffer_(std::move(other.buffer_)) {}

Connection& Connection::operator=(Connection&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    buffer_ = std::move(other.buffer_);
  }
  return *this;
}

Connection::~Connection() {
  if (fd_ >= 0) close(fd_);
}

void Connection::SendLine(std::string& line, Clock::time_point deadline) {
  for (size_t done = 0; done < line.size();) {
    WaitFor(fd_, POLLOUT, deadline, "privauctiond on " + path_ + " did not take the request in time");
    const ssize_t n = send(fd_, line.data() + done, line.size() - done, MSG_NOSIGNAL);
    if (n > 0) {
      done += static_cast<size_t>(n);
    } else if (n < 0 && errno != EINTR && errno != EAGAIN) {
      throw DaemonUnavailable("cannot send to privauctiond on " + path_ + ": " +
                              std::strerror(errno));
    }
  }
}

std::string Connection::ReadLine(Clock::time_point deadline) {
  for (;;) {
    if (const size_t nl = buffer_.find('\n'); nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      return line;
    }
    if (buffer_.size() > kMaxResponseBytes) {
      throw ProtocolError("the response of privauctiond on " + path_ + " is too long");
    }
    WaitFor(fd_, POLLIN, deadline, "no answer from privauctiond on " + path_ + " in time");
    char chunk[16384];
    const ssize_t n = recv(fd_, chunk, sizeof(chunk), 0);
    if (n > 0) {
      buffer_.append(chunk, static_cast<size_t>(n));
    } else if (n == 0) {
      throw DaemonUnavailable("privauctiond on " + path_ + " closed the connection");
    } else if (errno != EINTR && errno != EAGAIN) {
      throw DaemonUnavailable("cannot read from privauctiond on " + path_ + ": " +
                              std::strerror(errno));
    }
  }
}

json Connection::Call(const json& request, std::chrono::milliseconds timeout) {
  if (fd_ < 0) throw std::logic_error("the connection was moved from");
  const Clock::time_point deadline = Clock::now() + timeout;
  std::string line = request.dump() + "\n";
  try {
    SendLine(line, deadline);
  } catch (...) {
    Wipe(line);
    throw;
  }
  Wipe(line);
  return NextUntil(deadline);
}

json Connection::Next(std::chrono::milliseconds timeout) {
  if (fd_ < 0) throw std::logic_error("the connection was moved from");
  return NextUntil(Clock::now() + std::max(timeout, std::chrono::milliseconds(0)));
}

json Connection::NextUntil(Clock::time_point deadline) {
  const std::string response = ReadLine(deadline);
  json parsed = json::parse(response, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_discarded() || !parsed.is_object()) {
    throw ProtocolError("privauctiond on " + path_ + " sent a response that is not a JSON object");
  }
  // A daemon of another API version (doc/api.md, "Versions"); one without the field predates
  // versions and speaks API 1.
  if (const auto api = parsed.find("api"); api != parsed.end() && *api != kApiVersion) {
    throw ApiError("unsupported_api", "privauctiond on " + path_ + " speaks API " + api->dump() +
                                          "; this client speaks API " +
                                          std::to_string(kApiVersion));
  }
  return parsed;
}

// ---------------------------------------------------------------- Client

Result ResultFrom(const json& r) {
  Result out;
  out.auction = Str(r, "auction");
  out.state = Str(r, "state");
  if (const auto t = r.find("task"); t != r.end() && t->is_number_integer()) out.task = t->get<int>();
  out.task_name = Str(r, "task_name");
  out.reason = Str(r, "reason");
  out.participants = Strings(r, "participants");
  out.attempts = Int(r, "attempts");
  return out;
}

Event EventFrom(const json& e) {
  Event out;
  out.kind = Str(e, "event");
  out.auction = Str(e, "auction");
  out.tasks = Int(e, "tasks");
  out.attempt = Int(e, "attempt");
  out.participants = Strings(e, "participants");
  out.reason = Str(e, "reason");
  if (out.kind == "result") out.result = ResultFrom(e);
  return out;
}

Client::Client(std::string socket_path, std::chrono::milliseconds timeout)
    : path_(std::move(socket_path)), timeout_(timeout) {}

json Client::Call(const json& request, std::chrono::milliseconds timeout) {
  if (!connection_) connection_.emplace(Connection::Open(path_));
  json response;
  try {
    response = connection_->Call(request, timeout);
  } catch (const Error&) {
    connection_.reset();  // the stream may be out of step now: the next request reconnects
    throw;
  }
  if (response.value("ok", false) != true) {
    const json err = response.value("error", json::object());
    throw ApiError(err.value("code", "error"), err.value("message", ""));
  }
  return response;
}

void Client::Submit(const std::string& auction, const std::vector<int64_t>& values,
                    const SubmitOptions& options) {
  json request = {{"op", "submit"}, {"auction", auction}, {"values", values}};
  // The encoded line is wiped by Connection::Call; the json object's own integers are zeroed
  // here, also when the call throws.
  struct ZeroValues {
    json& values;
    ~ZeroValues() {
      for (auto& v : values) v = 0;
    }
  } zero{request["values"]};
  if (!options.tasks.empty()) request["tasks"] = options.tasks;
  if (options.value_bits) request["value_bits"] = *options.value_bits;
  Call(request, timeout_);
}

void Client::Withdraw(const std::string& auction) {
  Call({{"op", "withdraw"}, {"auction", auction}}, timeout_);
}

Result Client::GetResult(const std::string& auction, std::chrono::milliseconds wait) {
  const double seconds = std::chrono::duration<double>(wait).count();
  return ResultFrom(
      Call({{"op", "result"}, {"auction", auction}, {"wait", seconds}}, timeout_ + wait));
}

json Client::Status() { return Call({{"op", "status"}}, timeout_); }

void Client::Watch(const std::optional<std::string>& auction,
                   const std::function<bool(const Event&)>& on_event,
                   std::chrono::milliseconds per_event) {
  json request = {{"op", "watch"}};
  if (auction) request["auction"] = *auction;
  const json first = Call(request, timeout_);
  if (first.value("watching", false) != true) {
    throw ProtocolError("privauctiond on " + path_ + " did not start the watch");
  }
  while (true) {
    json e;
    try {
      e = connection_->Next(per_event);
    } catch (const Error&) {
      connection_.reset();
      throw;
    }
    if (e.value("ok", false) != true) {
      connection_.reset();
      const json err = e.value("error", json::object());
      throw ApiError(err.value("code", "error"), err.value("message", ""));
    }
    const Event event = EventFrom(e);
    const bool more = on_event(event);
    if (auction && event.kind == "result") return;  // the connection takes requests again
    if (!more) {
      connection_.reset();  // a watch of every auction only ends with its connection
      return;
    }
  }
}

std::vector<int64_t> RideShareRow(Point robot, const std::vector<Point>& rides, int value_bits,
                                  double max_distance) {
  if (value_bits < 2 || value_bits > 40) throw std::invalid_argument("value_bits must be 2 to 40");
  if (!(max_distance > 0)) throw std::invalid_argument("max_distance must be positive");
  const double top = static_cast<double>((int64_t{1} << (value_bits - 1)) - 1);
  std::vector<int64_t> row;
  row.reserve(rides.size());
  for (const Point& p : rides) {
    const double d = std::min(std::hypot(p.x - robot.x, p.y - robot.y), max_distance);
    row.push_back(static_cast<int64_t>(std::llround(top * (1.0 - d / max_distance))));
  }
  return row;
}

}  // namespace privauction::client
