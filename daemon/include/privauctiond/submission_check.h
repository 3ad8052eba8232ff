// The checks of a submitted row that need no state (doc/daemon.md "Submissions and their
// errors"): its length against the fleet's max_tasks, the task names, the auction's value_bits
// against the fleet's (its ceiling), and every value against the auction's value_bits. Messages
// name positions and limits, never a value.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "privauctiond/api_types.h"
#include "privauctiond/config.h"

namespace privauctiond {

// `value_bits` is the auction's range (the submit's, or the fleet's when it gave none), or
// kDerivedValueBits: the values are then checked against the fleet's value_bits, the ceiling.
std::optional<ApiError> CheckRow(const AuctionConfig& config, int value_bits,
                                 const std::vector<int64_t>& values,
                                 const std::vector<std::string>& task_names);

}  // namespace privauctiond
