// The checks of a submitted row that need no state (doc/daemon.md "Submissions and their
// errors"): its length against the fleet's max_tasks, the task names, and every value against
// the fleet's value_bits. Messages name positions and limits, never a value.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "privauctiond/api_protocol.h"  // kMaxTaskNameBytes: one limit for the API and the service
#include "privauctiond/api_types.h"
#include "privauctiond/config.h"

namespace privauctiond {

std::optional<ApiError> CheckRow(const AuctionConfig& config, const std::vector<int64_t>& values,
                                 const std::vector<std::string>& task_names);

}  // namespace privauctiond
