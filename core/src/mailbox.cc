#include "privauction/mailbox.h"

#include <algorithm>

#include "privauction/random.h"
#include "privauction/wire.h"

namespace privauction {

namespace {
constexpr size_t kEndedSessionsKept = 64;
}

bool Mailbox::Deliver(Frame frame) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (std::find(ended_.begin(), ended_.end(), frame.session) != ended_.end()) {
      SecureWipe(frame.payload.data(), frame.payload.size());
      return true;
    }
    const uint64_t size = frame.payload.size();
    const bool known_sender = frame.from >= 0 && frame.from < parties_;
    if (known_sender && max_parked_ > 0 && parked_bytes_[frame.from] + size > max_parked_) {
      return false;
    }
    if (frame.type == FrameType::kAbort) {
      // A peer sends its latest abort again when a link comes up: an exact repeat is dropped.
      // A new announcement from the same sender (it learned of an earlier abort, engine.cc's
      // Fail) is kept: the flooding of the least abort depends on it.
      auto& list = aborts_[frame.session];
      if (std::any_of(list.begin(), list.end(), [&](const auto& entry) {
            return entry.first == frame.from && entry.second == frame.payload;
          })) {
        ++duplicates_;
        SecureWipe(frame.payload.data(), frame.payload.size());
        return true;
      }
      list.emplace_back(frame.from, std::move(frame.payload));
    } else {
      auto [it, inserted] =
          data_.try_emplace(Key{frame.session, frame.step, frame.from}, std::move(frame.payload));
      if (!inserted) {
        ++duplicates_;
        SecureWipe(frame.payload.data(), frame.payload.size());
        return true;
      }
    }
    if (known_sender) parked_bytes_[frame.from] += size;
  }
  cv_.notify_all();
  return true;
}

void Mailbox::SetLinkLost(int peer, bool lost) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (peer >= 0 && peer < parties_) lost_[peer] = lost;
  }
  cv_.notify_all();
}

bool Mailbox::LinkLost(int peer) const {
  std::lock_guard<std::mutex> lock(mu_);
  return peer >= 0 && peer < parties_ && lost_[peer];
}

Result<Bytes> Mailbox::Take(int from, uint64_t session, uint64_t step,
                            Clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mu_);
  const Key key{session, step, from};
  while (true) {
    // Once the deadline has passed, this party's own timeout is an observation in its own
    // right: report it even if another party's abort arrived meanwhile, so that the engine's
    // agreement (least step wins) sees both.
    const bool expired = Clock::now() >= deadline;
    auto ab = aborts_.find(session);
    if (!expired && ab != aborts_.end() && !ab->second.empty()) {
      const auto& [sender, payload] = ab->second.front();
      Result<AbortInfo> info = DecodeAbort(payload, session);
      if (!info.ok()) {
        return Status::Aborted(AbortInfo{session, step, sender, StatusCode::kDataLoss});
      }
      return Status::Aborted(*info);
    }
    auto it = data_.find(key);
    if (it != data_.end()) {
      Bytes out = std::move(it->second);
      data_.erase(it);
      if (from >= 0 && from < parties_) parked_bytes_[from] -= out.size();
      return out;
    }
    if (from >= 0 && from < parties_ && lost_[from]) {
      return Status::Unavailable("link to party " + std::to_string(from) + " lost");
    }
    if (expired) {
      return Status::DeadlineExceeded("no frame from party " + std::to_string(from) +
                                      " for step " + std::to_string(step));
    }
    cv_.wait_until(lock, deadline);
  }
}

std::vector<std::pair<int, Bytes>> Mailbox::CollectAborts(uint64_t session, int self,
                                                          Clock::time_point until) {
  std::unique_lock<std::mutex> lock(mu_);
  auto complete = [&] {
    auto it = aborts_.find(session);
    if (it == aborts_.end()) return false;
    std::vector<bool> seen(parties_, false);
    for (const auto& [sender, payload] : it->second) {
      if (sender >= 0 && sender < parties_) seen[sender] = true;
    }
    for (int p = 0; p < parties_; ++p) {
      if (p != self && !seen[p] && !lost_[p]) return false;
    }
    return true;
  };
  cv_.wait_until(lock, until, complete);
  auto it = aborts_.find(session);
  if (it == aborts_.end()) return {};
  return it->second;
}

void Mailbox::EndSession(uint64_t session) {
  std::lock_guard<std::mutex> lock(mu_);
  // Parked payloads may hold shares or keys: wiped, not just freed.
  auto release = [&](int sender, Bytes& payload) {
    if (sender >= 0 && sender < parties_) parked_bytes_[sender] -= payload.size();
    SecureWipe(payload.data(), payload.size());
  };
  for (auto it = data_.lower_bound(Key{session, 0, -1});
       it != data_.end() && std::get<0>(it->first) == session;) {
    release(std::get<2>(it->first), it->second);
    it = data_.erase(it);
  }
  if (auto ab = aborts_.find(session); ab != aborts_.end()) {
    for (auto& [sender, payload] : ab->second) release(sender, payload);
    aborts_.erase(ab);
  }
  ended_.push_back(session);
  if (ended_.size() > kEndedSessionsKept) ended_.erase(ended_.begin());
}

uint64_t Mailbox::duplicates() const {
  std::lock_guard<std::mutex> lock(mu_);
  return duplicates_;
}

void Mailbox::DropSender(int sender) {
  std::lock_guard<std::mutex> lock(mu_);
  for (auto it = data_.begin(); it != data_.end();) {
    if (std::get<2>(it->first) != sender) {
      ++it;
      continue;
    }
    SecureWipe(it->second.data(), it->second.size());
    it = data_.erase(it);
  }
  for (auto& [session, list] : aborts_) {
    std::erase_if(list, [&](const auto& entry) { return entry.first == sender; });
  }
  if (sender >= 0 && sender < parties_) parked_bytes_[sender] = 0;
}

uint64_t Mailbox::parked_bytes(int sender) const {
  std::lock_guard<std::mutex> lock(mu_);
  return sender >= 0 && sender < parties_ ? parked_bytes_[sender] : 0;
}

size_t Mailbox::parked() const {
  std::lock_guard<std::mutex> lock(mu_);
  return data_.size();
}

}  // namespace privauction
