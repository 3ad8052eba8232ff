// Small records the fleet service keeps (fleet_service_impl.h), each with one job and its own
// bound. None locks: the service's mutex guards them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "privauctiond/api_types.h"

namespace privauctiond {

// Who waits for the final result of which auction (`result` with a wait, held connections).
class ResultWaiters {
 public:
  using Done = std::function<void(const AuctionResult&)>;
  // A fresh handle, never 0 (0 means "no such auction" to OnFinal's callers).
  uint64_t NewHandle() { return next_handle_++; }
  // Waits for `auction` under a fresh handle.
  uint64_t Add(const std::string& auction, Done done);
  void Cancel(uint64_t handle) { waiters_.erase(handle); }
  // Takes every waiter of `auction`: the calls to run, with `result`, once the lock is released.
  std::vector<std::function<void()>> Resolve(const std::string& auction,
                                             const AuctionResult& result);
  size_t size() const { return waiters_.size(); }

 private:
  std::map<uint64_t, std::pair<std::string, Done>> waiters_;
  uint64_t next_handle_ = 1;
};

// The auction ids that have ended here (final: never run again), the latest `capacity` of them.
class UsedIds {
 public:
  explicit UsedIds(size_t capacity) : capacity_(capacity) {}
  bool Contains(const std::string& id) const { return ids_.count(id) > 0; }
  void Remember(const std::string& id);
  size_t size() const { return ids_.size(); }

 private:
  size_t capacity_;
  std::set<std::string> ids_;
  std::deque<std::string> order_;
};

// Sessions whose start some daemon declined, and who, the latest `capacity` of them.
class DeclineLog {
 public:
  explicit DeclineLog(size_t capacity) : capacity_(capacity) {}
  void Record(uint64_t session, const std::string& who);
  // Whether `session` was declined; *who (if given) the first that declined it.
  bool Declined(uint64_t session, std::string* who = nullptr) const;
  size_t size() const { return log_.size(); }

 private:
  size_t capacity_;
  std::deque<std::pair<uint64_t, std::string>> log_;
};

}  // namespace privauctiond
