#include "privauctiond/start_plan.h"

namespace privauctiond {

namespace {

bool Member(const StartFacts& f, size_t i) { return f.member.empty() || f.member[i]; }

}  // namespace

StartPlan PlanStart(const StartFacts& f) {
  StartPlan plan;
  const size_t n = f.ids.size();
  const bool committee = !f.member.empty();
  int robots = 0, ready = 0, computing = 0, members = 0;
  uint64_t set = 0;
  std::string missing_member;
  for (size_t i = 0; i < n && i < 64; ++i) {
    if (f.robot[i]) ++robots;
    if (committee && f.member[i]) ++members;
    const bool in = f.live[i] && (f.robot[i] ? f.ready[i] : true);
    if (committee && f.member[i] && !in && missing_member.empty()) {
      missing_member = std::string("committee member ") + f.ids[i] +
                       (f.live[i] ? " is not ready" : " is not linked");
    }
    if (!in) continue;
    set |= uint64_t{1} << i;
    if (f.robot[i]) ++ready;
    if (Member(f, i)) ++computing;
  }
  const std::string count =
      std::to_string(ready) + " of " + std::to_string(robots) + " robots ready" +
      (committee ? ", " + std::to_string(computing) + " of " + std::to_string(members) +
                       " members"
                 : "");
  if (committee && computing < f.quorum) {  // a committee computes with enough members only
    plan.waiting = missing_member + " (" + std::to_string(computing) + " of " +
                   std::to_string(members) + " members, " + std::to_string(f.quorum) +
                   " needed)";
    return plan;
  }
  bool go = ready == robots && (!committee || computing == members);
  if (!go && f.attempt > 0 && !f.previous.empty()) {
    // A retry: every survivor of the attempt before that is still linked is back.
    go = true;
    for (size_t i = 0; i < n && i < f.previous.size(); ++i) {
      if (f.previous[i] && f.robot[i] && f.live[i] && !f.ready[i]) go = false;
    }
  }
  if (!go && !f.window_over) {
    plan.waiting = "gathering: " + count;
    return plan;
  }
  if (!committee && ready < f.quorum) {
    plan.waiting = "below quorum: " + count + ", quorum " + std::to_string(f.quorum);
    return plan;
  }
  if (ready == 0) {
    plan.waiting = "no robot ready";
    return plan;
  }
  if (computing < 3) {
    plan.waiting = count + ", but only " + std::to_string(computing) +
                   " computing peers are linked (at least 3 are needed)";
    return plan;
  }
  plan.start = true;
  plan.participants = set;
  return plan;
}

std::vector<std::string> ParticipantIds(const std::vector<std::string>& ids, uint64_t set) {
  std::vector<std::string> out;
  for (size_t i = 0; i < ids.size() && i < 64; ++i) {
    if (InSet(set, static_cast<int>(i))) out.push_back(ids[i]);
  }
  return out;
}

}  // namespace privauctiond
