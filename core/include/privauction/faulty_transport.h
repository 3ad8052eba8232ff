// FaultyTransport: wraps a Transport and misbehaves on purpose, for fault tests (after
// LevelDB's EnvWrapper). Faults apply to this party's outgoing data frames; everything else is
// passed through. Thread-compatible like the wrapped transport.
#pragma once

#include <chrono>
#include <cstdint>
#include <limits>

#include "privauction/field.h"
#include "privauction/transport.h"

namespace privauction {

struct FaultPlan {
  static constexpr uint64_t kNever = std::numeric_limits<uint64_t>::max();
  // Drop every outgoing data frame with step >= drop_from_step (to the parties in drop_to).
  uint64_t drop_from_step = kNever;
  uint64_t drop_to = ~uint64_t{0};  // bitmask of receivers
  // Corrupt (truncate by one byte and flip the count) outgoing data frames at this step.
  uint64_t corrupt_at_step = kNever;
  // Behave like a crashed process once dropping starts: send no abort frames either.
  bool silent = false;
  // Hang at this step, links up (a stuck peer): the first Send of a data frame with step >=
  // stall_at_step sends nothing and blocks until an abort of the session arrives (it then
  // returns that abort, which the engine adopts) or stall_limit passes.
  uint64_t stall_at_step = kNever;
  std::chrono::milliseconds stall_limit{600000};
  // A slow party: before its first data frame of this step, sleep `pause_for` once (as a long
  // local computation would), then go on normally.
  uint64_t pause_at_step = kNever;
  std::chrono::milliseconds pause_for{0};
  // Test hook: an actively cheating party (doc/threat-model.md, "Malicious security"). In
  // every data frame of step test_cheat_step to a receiver in test_cheat_to, element
  // (test_cheat_element mod the frame's count) gets test_cheat_delta added. To every receiver
  // of a reshare that is a consistent sharing of a wrong product; to one, an inconsistent
  // share. Needs the Field (FaultyTransport's third argument); daemons never make a plan.
  uint64_t test_cheat_step = kNever;
  uint64_t test_cheat_to = ~uint64_t{0};
  uint64_t test_cheat_element = 0;
  uint64_t test_cheat_delta = 1;
  // Instead of the same error to each receiver j, delta * (1 - x_j / x_self) (Shamir points
  // x_j = j + 1): a degree-1 polynomial that is 0 at the cheater's own share and delta at 0,
  // so a reshare to everyone becomes a consistent sharing of a product off by delta.
  bool test_cheat_consistent = false;
};

class FaultyTransport final : public Transport {
 public:
  FaultyTransport(Transport& inner, FaultPlan plan, const Field* field = nullptr)
      : inner_(inner), plan_(plan), field_(field) {}

  int self() const override { return inner_.self(); }
  int parties() const override { return inner_.parties(); }
  Status Send(int to, uint64_t session, uint64_t step, Bytes payload) override;
  Result<Bytes> Receive(int from, uint64_t session, uint64_t step,
                        Clock::time_point deadline) override {
    return inner_.Receive(from, session, step, deadline);
  }
  void SendAbort(uint64_t session, const Bytes& encoded) override {
    if (!plan_.silent) inner_.SendAbort(session, encoded);
  }
  std::vector<std::pair<int, Bytes>> CollectAborts(uint64_t session,
                                                   Clock::time_point until) override {
    return inner_.CollectAborts(session, until);
  }
  void EndSession(uint64_t session) override { inner_.EndSession(session); }

  uint64_t dropped() const { return dropped_; }
  uint64_t corrupted() const { return corrupted_; }
  bool stalled() const { return stalled_; }
  uint64_t cheated() const { return cheated_; }

 private:
  void Cheat(int to, Bytes& payload);

  Transport& inner_;
  FaultPlan plan_;
  const Field* field_;
  uint64_t dropped_ = 0;
  uint64_t cheated_ = 0;
  uint64_t corrupted_ = 0;
  bool stalled_ = false;
  bool paused_ = false;
};

}  // namespace privauction
