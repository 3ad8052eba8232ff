#include "privauctiond/service_records.h"

#include <algorithm>

namespace privauctiond {

uint64_t ResultWaiters::Add(const std::string& auction, Done done) {
  const uint64_t handle = NewHandle();
  waiters_.emplace(handle, std::make_pair(auction, std::move(done)));
  return handle;
}

std::vector<std::function<void()>> ResultWaiters::Resolve(const std::string& auction,
                                                          const AuctionResult& result) {
  std::vector<std::function<void()>> calls;
  for (auto it = waiters_.begin(); it != waiters_.end();) {
    if (it->second.first == auction) {
      calls.push_back([done = std::move(it->second.second), result] { done(result); });
      it = waiters_.erase(it);
    } else {
      ++it;
    }
  }
  return calls;
}

const AuctionResult* ResultStore::Find(const std::string& auction) const {
  auto it = results_.find(auction);
  return it == results_.end() ? nullptr : &it->second.result;
}

std::vector<std::function<void()>> ResultStore::Put(const std::string& auction,
                                                    AuctionResult result, Clock::time_point now) {
  const auto it = results_.emplace(auction, Final{std::move(result), now}).first;
  return waiters_.Resolve(auction, it->second.result);
}

void ResultStore::Expire(Clock::time_point now, Clock::duration keep, size_t keep_count) {
  std::vector<std::pair<Clock::time_point, std::string>> kept;
  for (auto it = results_.begin(); it != results_.end();) {
    if (now - it->second.at >= keep) {
      it = results_.erase(it);
    } else {
      kept.emplace_back(it->second.at, it->first);
      ++it;
    }
  }
  if (kept.size() <= keep_count) return;
  std::sort(kept.begin(), kept.end());
  for (size_t i = 0; i + keep_count < kept.size(); ++i) results_.erase(kept[i].second);
}

void UsedIds::Remember(const std::string& id) {
  if (!ids_.insert(id).second) return;
  order_.push_back(id);
  while (order_.size() > capacity_) {
    ids_.erase(order_.front());
    order_.pop_front();
  }
}

void DeclineLog::Record(uint64_t session, const std::string& who) {
  log_.emplace_back(session, who);
  while (log_.size() > capacity_) log_.pop_front();
}

bool DeclineLog::Declined(uint64_t session, std::string* who) const {
  for (const auto& [s, w] : log_) {
    if (s == session) {
      if (who != nullptr) *who = w;
      return true;
    }
  }
  return false;
}

}  // namespace privauctiond
