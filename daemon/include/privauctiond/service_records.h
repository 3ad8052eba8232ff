// Small records the fleet service keeps (fleet_service_impl.h), each with one job and its own
// bound. None locks: the service's mutex guards them.
#pragma once

#include <chrono>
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

// The final results this daemon keeps for its robot software (`result`), with their waiters:
// each is kept `keep` after it ended, and at most `keep_count` of them (the oldest go first).
class ResultStore {
 public:
  using Clock = std::chrono::steady_clock;
  // nullptr when `auction` has no final result here (pending, unknown or expired).
  const AuctionResult* Find(const std::string& auction) const;
  // Records the final result of `auction` (a second one is ignored: an auction ends once) and
  // takes its waiters: the calls to run, with the result, once the lock is released.
  std::vector<std::function<void()>> Put(const std::string& auction, AuctionResult result,
                                         Clock::time_point now);
  void Expire(Clock::time_point now, Clock::duration keep, size_t keep_count);
  ResultWaiters& waiters() { return waiters_; }
  size_t size() const { return results_.size(); }

 private:
  struct Final {
    AuctionResult result;
    Clock::time_point at;
  };
  std::map<std::string, Final> results_;
  ResultWaiters waiters_;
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
