#include "privauctiond/service_records.h"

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
