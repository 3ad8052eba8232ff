// The coordinator's choice of an auction's participants (doc/daemon.md, "Participants"): the
// rule alone, on public facts (who is registered, linked, ready), so that it is tested without
// a fleet. FleetService gathers the facts of one waiting auction id into a StartFacts.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace privauctiond {

// Everything per mesh index (the fleet's sorted ids), this daemon included.
struct StartFacts {
  std::vector<std::string> ids;
  std::vector<bool> robot;   // a robot (else a helper)
  std::vector<bool> member;  // committee mode: a member; empty: every peer computes
  std::vector<bool> live;    // this daemon, or its link to this daemon is up
  std::vector<bool> ready;   // a robot that announced the id with its task list at `attempt`
  // A retry: the participants of the attempt before (empty: a first run, or not known here).
  std::vector<bool> previous;
  int attempt = 0;
  bool window_over = false;  // the gathering window of this id and attempt has passed
  int quorum = 1;            // robots needed (no committee); committee mode: members needed
};

struct StartPlan {
  bool start = false;
  uint64_t participants = 0;  // start: bit i = mesh index i
  // !start: why not yet, for status and the journal ("gathering: 5 of 7 robots ready").
  std::string waiting;
};

StartPlan PlanStart(const StartFacts& f);

// The participants' ids, in mesh order.
std::vector<std::string> ParticipantIds(const std::vector<std::string>& ids, uint64_t set);
inline bool InSet(uint64_t set, int index) {
  return index >= 0 && index < 64 && ((set >> index) & 1) != 0;
}
// The set as one flag per mesh index, n of them.
inline std::vector<bool> SetBits(uint64_t set, int n) {
  std::vector<bool> out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) out[static_cast<size_t>(i)] = InSet(set, i);
  return out;
}

}  // namespace privauctiond
