#include "values.h"

#include <charconv>

#include "privauctiond/auction_names.h"

namespace privauctiond::ctl {
namespace {

using privauction::Result;
using privauction::Status;

std::vector<std::string_view> SplitCommas(std::string_view text) {
  std::vector<std::string_view> parts;
  size_t start = 0;
  for (;;) {
    const size_t comma = text.find(',', start);
    parts.push_back(text.substr(start, comma == std::string_view::npos ? comma : comma - start));
    if (comma == std::string_view::npos) return parts;
    start = comma + 1;
  }
}

std::string_view Trim(std::string_view s) {
  const size_t first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}

std::string Position(size_t i, size_t n) {
  return std::to_string(i + 1) + " of " + std::to_string(n);
}

}  // namespace

Result<std::vector<int64_t>> ParseValues(std::string_view text) {
  if (Trim(text).empty()) return Status::InvalidArgument("no values given");
  const std::vector<std::string_view> parts = SplitCommas(text);
  std::vector<int64_t> values;
  values.reserve(parts.size());
  for (size_t i = 0; i < parts.size(); ++i) {
    std::string_view p = Trim(parts[i]);
    if (p.empty()) return Status::InvalidArgument("value " + Position(i, parts.size()) + " is empty");
    const bool plus = p[0] == '+';  // from_chars takes '-' only
    if (plus) p.remove_prefix(1);
    int64_t v = 0;
    const auto [end, ec] = std::from_chars(p.data(), p.data() + p.size(), v);
    if (ec == std::errc::result_out_of_range) {
      return Status::InvalidArgument("value " + Position(i, parts.size()) +
                                     " does not fit in 64 bits");
    }
    if (ec != std::errc() || end != p.data() + p.size() || (plus && p[0] == '-')) {
      return Status::InvalidArgument("value " + Position(i, parts.size()) +
                                     " is not an integer");
    }
    values.push_back(v);
  }
  return values;
}

Result<std::vector<std::string>> ParseTaskNames(std::string_view text) {
  const std::vector<std::string_view> parts = SplitCommas(text);
  std::vector<std::string> names;
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string_view p = parts[i];
    if (auto problem = TaskNameProblem(p)) {
      return Status::InvalidArgument("task name " + Position(i, parts.size()) + " " + *problem);
    }
    names.emplace_back(p);
  }
  return names;
}

Status ValidateAuctionId(std::string_view id) {
  if (auto problem = AuctionIdProblem(id)) return Status::InvalidArgument(*problem);
  return Status::Ok();
}

}  // namespace privauctiond::ctl
