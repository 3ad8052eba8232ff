#include "api_client.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

#include "privauctiond/api_protocol.h"  // kApiVersion
#include "privauctiond/fleet_pki.h"  // WipeSecret

namespace privauctiond::ctl {
namespace {

using privauction::Result;
using privauction::Status;
using Clock = std::chrono::steady_clock;

std::string Hint(int err) {
  if (err == EACCES || err == EPERM) return " (is this user in the daemon's [api] group?)";
  return " (is privauctiond running?)";
}

// Milliseconds left until deadline, for poll (0 when it has passed).
int MillisLeft(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  if (left.count() <= 0) return 0;
  return left.count() > 1 << 30 ? 1 << 30 : static_cast<int>(left.count());
}

// Waits until fd is ready for `events`; DeadlineExceeded at the deadline.
Status WaitFor(int fd, short events, Clock::time_point deadline, const std::string& what) {
  for (;;) {
    pollfd p{fd, events, 0};
    const int n = poll(&p, 1, MillisLeft(deadline));
    if (n > 0) return Status::Ok();
    if (n == 0) return Status::DeadlineExceeded(what);
    if (errno != EINTR) return Status::Unavailable(what + ": " + std::strerror(errno));
  }
}

}  // namespace

Result<ApiClient> ApiClient::Connect(const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    return Status::InvalidArgument("socket path must have 1 to " +
                                   std::to_string(sizeof(addr.sun_path) - 1) + " bytes: " + path);
  }
  std::memcpy(addr.sun_path, path.data(), path.size());
  const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return Status::Internal(std::string("cannot create a socket: ") + std::strerror(errno));
  int rc;
  do {
    rc = connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr));
  } while (rc != 0 && errno == EINTR);
  if (rc != 0) {
    const int err = errno;
    close(fd);
    return Status::Unavailable("cannot connect to " + path + ": " + std::strerror(err) + Hint(err));
  }
  return ApiClient(fd, path);
}

ApiClient::ApiClient(ApiClient&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      path_(std::move(other.path_)),
      buffer_(std::move(other.buffer_)) {}

ApiClient& ApiClient::operator=(ApiClient&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    buffer_ = std::move(other.buffer_);
  }
  return *this;
}

ApiClient::~ApiClient() {
  if (fd_ >= 0) close(fd_);
}

Status ApiClient::SendLine(std::string& line, Clock::time_point deadline) {
  for (size_t done = 0; done < line.size();) {
    PA_RETURN_IF_ERROR(WaitFor(fd_, POLLOUT, deadline, "privauctiond on " + path_ +
                                                           " did not take the request in time"));
    const ssize_t n = send(fd_, line.data() + done, line.size() - done, MSG_NOSIGNAL);
    if (n > 0) {
      done += static_cast<size_t>(n);
    } else if (n < 0 && errno != EINTR && errno != EAGAIN) {
      return Status::Unavailable("cannot send to privauctiond on " + path_ + ": " +
                                 std::strerror(errno));
    }
  }
  return Status::Ok();
}

Result<std::string> ApiClient::ReadLine(Clock::time_point deadline) {
  for (;;) {
    if (const size_t nl = buffer_.find('\n'); nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      return line;
    }
    if (buffer_.size() > kMaxResponseBytes) {
      return Status::DataLoss("the response of privauctiond on " + path_ + " is too long");
    }
    PA_RETURN_IF_ERROR(WaitFor(fd_, POLLIN, deadline, "no answer from privauctiond on " + path_ +
                                                          " in time"));
    char chunk[16384];
    const ssize_t n = recv(fd_, chunk, sizeof(chunk), 0);
    if (n > 0) {
      buffer_.append(chunk, static_cast<size_t>(n));
    } else if (n == 0) {
      return Status::Unavailable("privauctiond on " + path_ + " closed the connection");
    } else if (errno != EINTR && errno != EAGAIN) {
      return Status::Unavailable("cannot read from privauctiond on " + path_ + ": " +
                                 std::strerror(errno));
    }
  }
}

Result<nlohmann::json> ApiClient::Call(const nlohmann::json& request,
                                       std::chrono::milliseconds timeout) {
  if (fd_ < 0) return Status::FailedPrecondition("the API client was moved from");
  const Clock::time_point deadline = Clock::now() + timeout;
  std::string line = request.dump() + "\n";
  const Status sent = SendLine(line, deadline);
  privauctiond::WipeSecret(line);
  PA_RETURN_IF_ERROR(sent);
  return NextUntil(deadline);
}

Result<nlohmann::json> ApiClient::Next(std::chrono::milliseconds timeout) {
  if (fd_ < 0) return Status::FailedPrecondition("the API client was moved from");
  return NextUntil(Clock::now() + std::max(timeout, std::chrono::milliseconds(0)));
}

Result<nlohmann::json> ApiClient::NextUntil(std::chrono::steady_clock::time_point deadline) {
  PA_ASSIGN_OR_RETURN(std::string response, ReadLine(deadline));
  nlohmann::json parsed = nlohmann::json::parse(response, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_discarded() || !parsed.is_object()) {
    return Status::DataLoss("privauctiond on " + path_ + " sent a response that is not a JSON "
                            "object");
  }
  // A daemon of another API version (doc/api.md, "Versions"); one without the field predates
  // versions and speaks API 1.
  if (const auto api = parsed.find("api"); api != parsed.end() && *api != kApiVersion) {
    return Status::FailedPrecondition("privauctiond on " + path_ + " speaks API " + api->dump() +
                                      "; this privauctionctl speaks API " +
                                      std::to_string(kApiVersion));
  }
  return parsed;
}

}  // namespace privauctiond::ctl
