// privauctionctl's ApiClient over libprivauction-client (api_client.h).
#include "api_client.h"

#include <stdexcept>
#include <utility>

namespace privauctiond::ctl {
namespace {

using privauction::Result;
using privauction::Status;
namespace client = privauction::client;

// The library's exceptions as the Status codes privauctionctl acts on (status --diagnose reads
// Unavailable and DeadlineExceeded as "the daemon cannot be reached").
template <typename F>
auto Guard(F f) -> Result<decltype(f())> {
  try {
    return f();
  } catch (const client::Timeout& e) {
    return Status::DeadlineExceeded(e.what());
  } catch (const client::DaemonUnavailable& e) {
    return Status::Unavailable(e.what());
  } catch (const client::ProtocolError& e) {
    return Status::DataLoss(e.what());
  } catch (const client::ApiError& e) {  // a daemon of another API version
    std::string message = e.message();
    if (const size_t at = message.find("; this client speaks"); at != std::string::npos) {
      message.replace(at, 20, "; this privauctionctl speaks");
    }
    return Status::FailedPrecondition(message);
  } catch (const std::invalid_argument& e) {
    return Status::InvalidArgument(e.what());
  } catch (const std::exception& e) {
    return Status::Internal(e.what());
  }
}

}  // namespace

Result<ApiClient> ApiClient::Connect(const std::string& path) {
  Result<client::Connection> c = Guard([&] { return client::Connection::Open(path); });
  if (!c.ok()) return c.status();
  return ApiClient(std::move(c).value());
}

Result<nlohmann::json> ApiClient::Call(const nlohmann::json& request,
                                       std::chrono::milliseconds timeout) {
  return Guard([&] { return connection_.Call(request, timeout); });
}

Result<nlohmann::json> ApiClient::Next(std::chrono::milliseconds timeout) {
  return Guard([&] { return connection_.Next(timeout); });
}

}  // namespace privauctiond::ctl
