// What privauctionctl reads from its command line for the API: a robot's valuation row
// ("v1,v2,..."), task names ("NAME,..."), auction ids. Pure functions, no I/O.
//
// Secrets: a row is a robot's private valuation. Errors name the position of a bad value
// ("value 3 of 5 is not an integer"), never the value itself.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "privauction/status.h"

namespace privauctiond::ctl {

// Integers separated by commas (spaces, tabs and newlines around each are ignored, so a row can
// come from a file or a pipe), each in [-2^63, 2^63). InvalidArgument naming the position for
// an empty entry, a non-integer or an overflow; for no values at all.
privauction::Result<std::vector<int64_t>> ParseValues(std::string_view text);

// Task names separated by commas, each 1 to 64 bytes of printable ASCII other than ','.
privauction::Result<std::vector<std::string>> ParseTaskNames(std::string_view text);

// InvalidArgument unless id is 1 to 64 characters of [A-Za-z0-9._-] (doc/api.md).
privauction::Status ValidateAuctionId(std::string_view id);

}  // namespace privauctiond::ctl
