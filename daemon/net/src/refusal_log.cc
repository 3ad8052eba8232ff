#include "privauctiond/net/refusal_log.h"

#include <algorithm>
#include <utility>

namespace privauctiond::net {

namespace {

// "60 s", "1500 ms".
std::string Duration(std::chrono::milliseconds d) {
  const auto ms = d.count();
  return ms % 1000 == 0 ? std::to_string(ms / 1000) + " s" : std::to_string(ms) + " ms";
}

}  // namespace

RefusalLog::RefusalLog(std::chrono::milliseconds interval, int max_addresses,
                       std::shared_ptr<spdlog::logger> log)
    : interval_(interval),
      capacity_(static_cast<size_t>(std::max(1, max_addresses))),
      log_(std::move(log)) {}

void RefusalLog::Refused(const std::string& source, const std::string& remote,
                         const std::string& reason, Clock::time_point now) {
  auto it = refusals_.find(source);
  if (it != refusals_.end() && now - it->second.since >= interval_) {
    EndInterval(source, it->second);  // the timer is late: end it here
    refusals_.erase(it);
    it = refusals_.end();
  }
  if (it != refusals_.end()) {
    ++it->second.more;
    it->second.last = reason;
    return;
  }
  if (refusals_.size() >= capacity_) {
    auto oldest = std::min_element(
        refusals_.begin(), refusals_.end(),
        [](const auto& a, const auto& b) { return a.second.since < b.second.since; });
    if (now - oldest->second.since >= interval_) {
      EndInterval(oldest->first, oldest->second);
      refusals_.erase(oldest);
    }
  }
  if (refusals_.size() >= capacity_) {
    // Every tracked address is inside its interval: count this one with the others'.
    if (untracked_.more > 0 && now - untracked_.since >= interval_) EndUntrackedInterval();
    if (untracked_.more == 0) untracked_.since = now;
    ++untracked_.more;
    untracked_.last = "from " + remote + ": " + reason;
  } else {
    refusals_.emplace(source, Tally{now, 0, {}});
    log_->warn("connection from {} refused: {}", remote, reason);
  }
}

void RefusalLog::EndIntervals(Clock::time_point now, bool all) {
  for (auto it = refusals_.begin(); it != refusals_.end();) {
    if (all || now - it->second.since >= interval_) {
      EndInterval(it->first, it->second);
      it = refusals_.erase(it);
    } else {
      ++it;
    }
  }
  if (untracked_.more > 0 && (all || now - untracked_.since >= interval_)) EndUntrackedInterval();
}

std::optional<RefusalLog::Clock::time_point> RefusalLog::NextDeadline() const {
  std::optional<Clock::time_point> first;
  for (const auto& [source, t] : refusals_) {
    if (!first || t.since < *first) first = t.since;
  }
  if (untracked_.more > 0 && (!first || untracked_.since < *first)) first = untracked_.since;
  if (!first) return std::nullopt;
  return *first + interval_;
}

void RefusalLog::EndInterval(const std::string& source, const Tally& t) const {
  if (t.more == 0) return;
  log_->warn("connection from {}: {} more refused in the last {} (last: {})", source, t.more,
             Duration(interval_), t.last);
}

void RefusalLog::EndUntrackedInterval() {
  if (untracked_.more == 0) return;
  log_->warn(
      "connections from more than {} addresses at once: {} refused from the others in "
      "the last {} (last: {})",
      capacity_, untracked_.more, Duration(interval_), untracked_.last);
  untracked_ = Tally{};
}

}  // namespace privauctiond::net
