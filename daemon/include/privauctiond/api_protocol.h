// The local API's wire format (doc/api.md): one JSON object per line in, one per line out.
// Pure functions, no I/O, no state: the server (api_server.h) frames lines and calls these.
//
// Errors: ParseRequest never throws and never crashes on any input (a fuzz test feeds it
// >= 10^5 random and mutated lines); it returns a typed request or the ApiError to send back.
// The Encode* functions never throw either; strings that are not valid UTF-8 are replaced, not
// rejected. No error message quotes a submitted value: values are named by position only.
//
// What the parser checks: JSON syntax, the object shape, `op`, field types, the auction id rule
// (ValidateAuctionId), `wait`'s range and `value_bits`' absolute range (2 to 40). Lengths
// against max_tasks, value_bits against the fleet's and values against the auction's
// value_bits are the fleet's rules and are checked by the AuctionService (auction_service.h).
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "privauctiond/api_types.h"
#include "privauctiond/auction_names.h"  // kMaxAuctionIdBytes, kMaxTaskNameBytes
#include "privauctiond/auction_service.h"

namespace privauctiond {

struct WithdrawRequest {
  std::string auction;
};
struct ResultRequest {
  std::string auction;
  std::chrono::milliseconds wait{0};  // 0: answer now
};
struct StatusRequest {};
// Streams this daemon's auction events on the connection until the client closes it (or the
// daemon stops); `auction` set: that auction's only, ending after its result.
struct WatchRequest {
  std::optional<std::string> auction;
};

// SubmitRequest (auction_service.h) comes back with `client` unset: the server fills it in.
using ApiRequest =
    std::variant<SubmitRequest, WithdrawRequest, ResultRequest, StatusRequest, WatchRequest>;

inline constexpr double kMaxWaitSeconds = 3600;
// The API version every response carries as "api" and a request may name (doc/api.md,
// "Versions"): fields are only added within a version, never removed or changed in meaning.
inline constexpr int kApiVersion = 1;

// nullopt if `id` is a valid auction id (AuctionIdProblem); else kBadAuctionId saying why.
std::optional<ApiError> ValidateAuctionId(std::string_view id);

// One request line (without its newline).
std::variant<ApiRequest, ApiError> ParseRequest(std::string_view line);

// Response lines, each ending in '\n'.
std::string EncodeError(const ApiError& error);
// {"ok":true,"auction":ID,"state":STATE} for submit ("accepted") and withdraw ("withdrawn").
std::string EncodeAck(std::string_view auction, std::string_view state);
std::string EncodeResult(std::string_view auction, const AuctionResult& result);
std::string EncodeStatus(const ServiceStatus& status, std::string_view version);
// {"ok":true,"api":1,"watching":true[,"auction":ID]}: a watch has begun.
std::string EncodeWatching(const std::optional<std::string>& auction);
// {"ok":true,"api":1,"event":KIND,"auction":ID,...}; a result event carries the fields of
// EncodeResult.
std::string EncodeEvent(const AuctionEvent& event);

}  // namespace privauctiond
