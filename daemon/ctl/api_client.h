// ApiClient: one connection to the local API of privauctiond (doc/api.md), for privauctionctl:
// libprivauction-client's Connection (privauction/client.h, the library robot software links
// too) with its exceptions turned into Status.
//
// Errors come back as Status: Unavailable when the daemon cannot be reached ("cannot connect to
// PATH: No such file or directory (is privauctiond running?)") or closes the connection,
// DeadlineExceeded when no answer arrives in time, DataLoss for a response that is not one JSON
// object or is longer than kMaxResponseBytes, FailedPrecondition for a daemon of another API
// version. A response with "ok": false is a successful Call (the caller reads the error
// object). Nothing throws.
//
// Threading: one ApiClient per thread; Call blocks the calling thread (poll with a deadline).
// Secrets: a request may carry a robot's values; Call wipes its encoded copy after sending and
// no error message contains request or response bytes.
#pragma once

#include <chrono>
#include <string>

#include <nlohmann/json.hpp>

#include "privauction/client.h"
#include "privauction/status.h"

namespace privauctiond::ctl {

class ApiClient {
 public:
  static constexpr size_t kMaxResponseBytes = privauction::client::kMaxResponseBytes;

  // Connects to the socket at `path`. InvalidArgument if the path does not fit a Unix socket
  // address; Unavailable (with the reason and a hint) if nothing accepts there.
  static privauction::Result<ApiClient> Connect(const std::string& path);

  // Sends `request` as one line and returns the next response line, parsed, waiting at most
  // `timeout` for it in all.
  privauction::Result<nlohmann::json> Call(const nlohmann::json& request,
                                           std::chrono::milliseconds timeout);
  // The next response line, parsed, waiting at most `timeout` (a watch's events: doc/api.md,
  // "Watch"). The same checks and errors as Call.
  privauction::Result<nlohmann::json> Next(std::chrono::milliseconds timeout);

 private:
  explicit ApiClient(privauction::client::Connection connection)
      : connection_(std::move(connection)) {}

  privauction::client::Connection connection_;
};

}  // namespace privauctiond::ctl
