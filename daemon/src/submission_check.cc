#include "privauctiond/submission_check.h"

#include "privauctiond/auction_names.h"
#include "privauctiond/control_message.h"  // kMinValueBits

namespace privauctiond {

std::optional<ApiError> CheckRow(const AuctionConfig& config, int value_bits,
                                 const std::vector<int64_t>& values,
                                 const std::vector<std::string>& task_names) {
  const size_t m = values.size();
  const size_t max_tasks = static_cast<size_t>(config.max_tasks);
  if (m == 0 || m > max_tasks) {
    return ApiError{ApiErrorCode::kWrongLength, "values: " + std::to_string(m) +
                                                    " values; a task list has 1 to " +
                                                    std::to_string(max_tasks) + " tasks"};
  }
  if (!task_names.empty() && task_names.size() != m) {
    return ApiError{ApiErrorCode::kWrongLength,
                    "tasks: " + std::to_string(task_names.size()) + " names for " +
                        std::to_string(m) + " values (one name per value)"};
  }
  for (size_t k = 0; k < task_names.size(); ++k) {
    if (auto problem = TaskNameProblem(task_names[k])) {
      return ApiError{ApiErrorCode::kBadRequest, "task name " + std::to_string(k + 1) + " of " +
                                                     std::to_string(m) + " " + *problem};
    }
  }
  // Derived: the values are checked against the ceiling; the auction finds the range itself.
  const int bits = value_bits == kDerivedValueBits ? config.value_bits : value_bits;
  if (bits < kMinValueBits || bits > config.value_bits) {
    return ApiError{ApiErrorCode::kOutOfRange,
                    "value_bits " + std::to_string(value_bits) + " is outside " +
                        std::to_string(kMinValueBits) + ".." + std::to_string(config.value_bits) +
                        " (this fleet's [auction] value_bits is the ceiling)"};
  }
  const int64_t lo = -(int64_t{1} << (bits - 1)), hi = int64_t{1} << (bits - 1);
  for (size_t k = 0; k < m; ++k) {
    if (values[k] < lo || values[k] >= hi) {
      return ApiError{ApiErrorCode::kOutOfRange,
                      "value " + std::to_string(k + 1) + " of " + std::to_string(m) +
                          " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) +
                          ") (value_bits " + std::to_string(bits) + ")"};
    }
  }
  return std::nullopt;
}

}  // namespace privauctiond
