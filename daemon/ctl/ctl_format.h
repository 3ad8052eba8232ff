// How privauctionctl shows the daemon's answers (doc/api.md): the result of an auction as one
// line and an exit code, the status object as a short report for an operator, an error
// response as one line. Pure functions over parsed JSON; a field of an unexpected type gives
// DataLoss, never an exception.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "privauction/status.h"

namespace privauctiond::ctl {

// privauctionctl's exit codes (doc/api.md).
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  // daemon unreachable, error response, I/O failure
inline constexpr int kExitUsage = 2;
inline constexpr int kExitAborted = 3;  // result: the auction aborted
inline constexpr int kExitPending = 4;  // result: still pending
inline constexpr int kExitMissed = 5;   // result: the auction ran without this robot

// A result response: the line to print ("auction a1: assigned task 2 (ride-2)") and the exit
// code of its state (0 assigned or unassigned, 3 aborted, 4 pending). DataLoss if the response
// has no known state or a task of the wrong type.
struct ResultView {
  std::string line;
  int exit_code = kExitFailure;
};
privauction::Result<ResultView> ViewResult(const nlohmann::json& response);

// The result object that `result --json` prints: the daemon's response as it came ("ok"
// included) with at least auction, state, task (index or null) and, when aborted, reason.
nlohmann::json ResultJson(const nlohmann::json& response);

// One watch event (doc/api.md, "Watch") as a line for people: "auction a1: submitted (3 tasks)",
// "auction a1: started (attempt 1, among robot-01, robot-02, robot-03)", "auction a1: attempt 1
// ended: REASON", and for a result the line of `result` (ViewResult; its exit code with it).
privauction::Result<ResultView> ViewEvent(const nlohmann::json& event);

// The status object as several lines for people (peers with link state, running, queued and
// waiting auctions with who is not ready, the last auction's figures).
privauction::Result<std::string> FormatStatus(const nlohmann::json& status);

// "out_of_range: value 3 of 5 is outside ..." for an error response ({"ok":false,...}).
std::string FormatError(const nlohmann::json& response);

}  // namespace privauctiond::ctl
