#include "privauction/mailbox.h"

#include <algorithm>
#include <string>

#include "privauction/random.h"
#include "privauction/wire.h"

namespace privauction {

namespace {
constexpr size_t kEndedSessionsKept = 64;

// Committee clients' steps and the daemon's set-up step: not engine rounds.
bool ReservedStep(uint64_t step) { return step >= kClientStepBase; }

std::string MiB(uint64_t bytes) { return std::to_string(bytes >> 20) + " MiB"; }
}  // namespace

MailboxLimits MailboxLimits::ForPeers(uint64_t bytes) {
  MailboxLimits l;
  l.bytes_per_sender = bytes;
  // An honest peer is at most a few rounds ahead of this party (every iteration has rounds
  // that need this party's frames), so it has a handful of frames parked; the bounds below are
  // far above that and far below what hurts a Pi.
  l.frames_per_sender = 4096;
  l.sessions_per_sender = 3;  // the current one, the set-up proposals (session 0), one spare
  l.step_window = uint64_t{1} << 20;
  l.abort_sessions_per_sender = 8;
  l.one_session_at_a_time = true;
  return l;
}

Mailbox::Mailbox(int parties, uint64_t max_parked_bytes_per_sender)
    : Mailbox(parties, [&] {
        MailboxLimits l;
        l.bytes_per_sender = max_parked_bytes_per_sender;
        return l;
      }()) {}

Mailbox::Mailbox(int parties, const MailboxLimits& limits)
    : parties_(parties), limits_(limits), lost_(parties, false), senders_(parties) {}

Status Mailbox::Deliver(Frame frame) {
  Status s;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (frame.from < 0 || frame.from >= parties_) {
      s = Status::InvalidArgument("frame from party " + std::to_string(frame.from) +
                                  ", outside 0.." + std::to_string(parties_ - 1));
    } else if (std::find(ended_.begin(), ended_.end(), frame.session) != ended_.end()) {
      SecureWipe(frame.payload.data(), frame.payload.size());
      return Status::Ok();
    } else {
      Sender& sender = senders_[frame.from];
      const uint64_t charge = frame.payload.size() + kParkedFrameOverhead;
      if (limits_.bytes_per_sender > 0 && sender.bytes + charge > limits_.bytes_per_sender) {
        s = Status::ResourceExhausted("more than " + MiB(limits_.bytes_per_sender) +
                                      " of frames parked from this peer");
      } else if (frame.type == FrameType::kAbort) {
        s = DeliverAbort(frame, sender, charge);
      } else {
        s = DeliverData(frame, sender, charge);
      }
    }
    if (!s.ok()) {
      SecureWipe(frame.payload.data(), frame.payload.size());
      return s;
    }
  }
  cv_.notify_all();
  return s;
}

Status Mailbox::DeliverAbort(Frame& frame, Sender& s, uint64_t charge) {
  // Aborts are checked whole on arrival: their culprit and reporter index party tables later.
  Result<AbortInfo> info = DecodeAbort(frame.payload, frame.session, parties_);
  if (!info.ok()) return info.status();
  auto& list = aborts_[frame.session];
  size_t from_sender = 0;
  for (const auto& [sender, payload] : list) {
    if (sender != frame.from) continue;
    // A peer sends its latest abort again when a link comes up: an exact repeat is dropped.
    // A new announcement from the same sender (it learned of an earlier abort, engine.cc's
    // Fail) is kept: the flooding of the least abort depends on it.
    if (payload == frame.payload) {
      ++duplicates_;
      SecureWipe(frame.payload.data(), frame.payload.size());
      return Status::Ok();
    }
    ++from_sender;
  }
  const size_t cap = limits_.aborts_per_session > 0 ? limits_.aborts_per_session
                                                    : static_cast<size_t>(parties_) + 1;
  if (from_sender >= cap) {
    if (list.empty()) aborts_.erase(frame.session);
    return Status::ResourceExhausted("more than " + std::to_string(cap) +
                                     " abort frames for one session from this peer");
  }
  if (std::find(s.abort_sessions.begin(), s.abort_sessions.end(), frame.session) ==
      s.abort_sessions.end()) {
    s.abort_sessions.push_back(frame.session);
    const size_t keep = std::max<size_t>(1, limits_.abort_sessions_per_sender);
    while (s.abort_sessions.size() > keep) ForgetAborts(frame.from, s.abort_sessions.front());
  }
  aborts_[frame.session].emplace_back(frame.from, std::move(frame.payload));
  s.bytes += charge;
  return Status::Ok();
}

Status Mailbox::DeliverData(Frame& frame, Sender& s, uint64_t charge) {
  if (limits_.step_window > 0 && !ReservedStep(frame.step)) {
    const uint64_t base =
        has_current_ && frame.session == current_session_ ? current_step_ : 0;
    if (frame.step > base + limits_.step_window) {
      return Status::ResourceExhausted(
          "data frame for step " + std::to_string(frame.step) + ", more than " +
          std::to_string(limits_.step_window) + " steps past this party's step " +
          std::to_string(base) + " of its session");
    }
  }
  if (limits_.frames_per_sender > 0 && s.frames >= limits_.frames_per_sender) {
    return Status::ResourceExhausted("more than " + std::to_string(limits_.frames_per_sender) +
                                     " frames parked from this peer");
  }
  if (limits_.sessions_per_sender > 0 && s.sessions.count(frame.session) == 0 &&
      s.sessions.size() >= limits_.sessions_per_sender) {
    return Status::ResourceExhausted("frames for more than " +
                                     std::to_string(limits_.sessions_per_sender) +
                                     " sessions parked from this peer");
  }
  auto [it, inserted] = data_.try_emplace(Key{frame.session, frame.step, frame.from},
                                          std::move(frame.payload));
  if (!inserted) {
    ++duplicates_;
    SecureWipe(frame.payload.data(), frame.payload.size());
    return Status::Ok();
  }
  s.bytes += charge;
  ++s.frames;
  ++s.sessions[frame.session];
  return Status::Ok();
}

// Takes one parked payload of `size` bytes off `sender`'s account (mu_ held).
void Mailbox::Uncharge(int sender, uint64_t session, size_t size, bool data) {
  Sender& s = senders_[sender];
  s.bytes -= std::min<uint64_t>(s.bytes, size + kParkedFrameOverhead);
  if (data) {
    if (s.frames > 0) --s.frames;
    auto it = s.sessions.find(session);
    if (it != s.sessions.end() && --it->second == 0) s.sessions.erase(it);
  }
}

// Uncharges and wipes one parked payload of `sender` (mu_ held).
void Mailbox::Release(int sender, uint64_t session, Bytes& payload, bool data) {
  Uncharge(sender, session, payload.size(), data);
  SecureWipe(payload.data(), payload.size());
}

void Mailbox::ForgetAborts(int sender, uint64_t session) {
  Sender& s = senders_[sender];
  std::erase(s.abort_sessions, session);
  auto ab = aborts_.find(session);
  if (ab == aborts_.end()) return;
  std::erase_if(ab->second, [&](auto& entry) {
    if (entry.first != sender) return false;
    Release(sender, session, entry.second, false);
    return true;
  });
  if (ab->second.empty()) aborts_.erase(ab);
}

// The receiver asks for (session, step): track where it is, and in one-session mode drop what
// other sessions left parked (frames of an auction this party never ran, or ran elsewhere).
void Mailbox::NoteTake(uint64_t session, uint64_t step) {
  if (ReservedStep(step)) return;
  if (!has_current_ || session != current_session_) {
    has_current_ = true;
    current_session_ = session;
    current_step_ = 0;
    if (limits_.one_session_at_a_time) {
      for (auto it = data_.begin(); it != data_.end();) {
        const auto& [s, st, from] = it->first;
        if (s == session || ReservedStep(st)) {
          ++it;
          continue;
        }
        Release(from, s, it->second, true);
        it = data_.erase(it);
      }
    }
  }
  current_step_ = std::max(current_step_, step);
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
  NoteTake(session, step);
  const Key key{session, step, from};
  while (true) {
    // Once the deadline has passed, this party's own timeout is an observation in its own
    // right: report it even if another party's abort arrived meanwhile, so that the engine's
    // agreement (least step wins) sees both.
    const bool expired = Clock::now() >= deadline;
    auto ab = aborts_.find(session);
    if (!expired && ab != aborts_.end() && !ab->second.empty()) {
      const auto& [sender, payload] = ab->second.front();
      Result<AbortInfo> info = DecodeAbort(payload, session, parties_);  // checked on arrival
      if (!info.ok()) {
        return Status::Aborted(AbortInfo{session, step, sender, StatusCode::kDataLoss});
      }
      return Status::Aborted(*info);
    }
    auto it = data_.find(key);
    if (it != data_.end()) {
      Bytes out = std::move(it->second);
      data_.erase(it);
      if (from >= 0 && from < parties_) Uncharge(from, session, out.size(), true);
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
    for (const auto& [sender, payload] : it->second) seen[sender] = true;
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
  for (auto it = data_.lower_bound(Key{session, 0, -1});
       it != data_.end() && std::get<0>(it->first) == session;) {
    Release(std::get<2>(it->first), session, it->second, true);
    it = data_.erase(it);
  }
  if (auto ab = aborts_.find(session); ab != aborts_.end()) {
    for (auto& [sender, payload] : ab->second) {
      Release(sender, session, payload, false);
      std::erase(senders_[sender].abort_sessions, session);
    }
    aborts_.erase(ab);
  }
  ended_.push_back(session);
  if (ended_.size() > kEndedSessionsKept) ended_.erase(ended_.begin());
}

uint64_t Mailbox::duplicates() const {
  std::lock_guard<std::mutex> lock(mu_);
  return duplicates_;
}

void Mailbox::DropSenderData(int sender, bool keep_current) {
  std::lock_guard<std::mutex> lock(mu_);
  if (sender < 0 || sender >= parties_) return;
  for (auto it = data_.begin(); it != data_.end();) {
    const auto& [session, step, from] = it->first;
    // Session 0 at a reserved step: a set-up proposal, stale once its link is gone (it must
    // not be read as the proposal of the peer's next link).
    const bool current = session != 0 && (ReservedStep(step) ||
                                          (has_current_ && session == current_session_));
    if (from != sender || (keep_current && current)) {
      ++it;
      continue;
    }
    Release(sender, std::get<0>(it->first), it->second, true);
    it = data_.erase(it);
  }
}

void Mailbox::DropSender(int sender) {
  if (sender < 0 || sender >= parties_) return;
  DropSenderData(sender, false);
  std::lock_guard<std::mutex> lock(mu_);
  while (!senders_[sender].abort_sessions.empty()) {
    ForgetAborts(sender, senders_[sender].abort_sessions.front());
  }
  senders_[sender] = Sender{};
}

uint64_t Mailbox::parked_bytes(int sender) const {
  std::lock_guard<std::mutex> lock(mu_);
  return sender >= 0 && sender < parties_ ? senders_[sender].bytes : 0;
}

size_t Mailbox::parked_frames(int sender) const {
  std::lock_guard<std::mutex> lock(mu_);
  return sender >= 0 && sender < parties_ ? senders_[sender].frames : 0;
}

size_t Mailbox::parked() const {
  std::lock_guard<std::mutex> lock(mu_);
  return data_.size();
}

size_t Mailbox::abort_entries() const {
  std::lock_guard<std::mutex> lock(mu_);
  size_t n = 0;
  for (const auto& [session, list] : aborts_) n += list.size();
  return n;
}

}  // namespace privauction
