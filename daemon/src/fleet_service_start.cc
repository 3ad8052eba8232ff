// The fleet's AuctionService, the start of an auction: who coordinates, whom an auction runs
// among (start_plan.h), the start message and whether to take it (start_rules.h), and what a
// robot left out of a start reads (missed). fleet_service_impl.h says how the pieces share the
// state; doc/daemon.md, "Participants" and "Starting", what they do.
#include "fleet_service_impl.h"

namespace privauctiond::fleet_detail {

bool FleetService::CoordinatorLocked() const {
  if (!Computes(self_)) return false;
  for (int p = 0; p < self_; ++p) {  // mesh order is id order
    if (Computes(p) && mesh_.Linked(p) && transport_.LinkUp(p)) return false;
  }
  return true;
}

StartFacts FleetService::FactsLocked(const std::string& id, const ReadyEntry& ref,
                                     const ReadySet& own, Clock::time_point now) {
  const int n = mesh_.parties();
  auto entry_of = [&](int p) -> const ReadyEntry* {
    if (p != self_) return readiness_.Of(p, id);
    auto it = own.find(id);
    return it == own.end() ? nullptr : &it->second;
  };
  StartFacts f;
  f.ids = mesh_.fleet();
  for (int p = 0; p < n; ++p) {
    const ReadyEntry* e = mesh_roles_[p] == PeerRole::kRobot ? entry_of(p) : nullptr;
    if (e != nullptr && SameList(*e, ref)) f.attempt = std::max(f.attempt, e->attempt);
  }
  for (int p = 0; p < n; ++p) {
    const bool robot = mesh_roles_[p] == PeerRole::kRobot;
    const ReadyEntry* e = robot ? entry_of(p) : nullptr;
    f.robot.push_back(robot);
    if (!order_.committee.empty()) f.member.push_back(Computes(p));
    f.live.push_back(Live(p) && (p == self_ || mesh_.Linked(p)));
    f.ready.push_back(e != nullptr && SameList(*e, ref) && e->attempt == f.attempt);
  }
  auto& seen = gather_[id];
  if (seen.second == Clock::time_point{} || seen.first != f.attempt) seen = {f.attempt, now};
  f.window_over = now - seen.second >= config_.auction.gather;
  if (auto rec = started_.find(id); f.attempt > 0 && rec != started_.end() &&
                                    rec->second.attempt == f.attempt - 1) {
    f.previous = SetBits(rec->second.participants, n);
  }
  f.quorum = order_.committee.empty() ? quorum_ : committee_quorum_;
  return f;
}

void FleetService::MaybeStartLocked() {
  if (shutting_down_ || !Computes(self_)) return;
  const auto now = Clock::now();
  const std::set<std::string> ids = KnownWaitingIdsLocked();
  const ReadySet own = OwnSetLocked();
  std::vector<std::pair<std::string, StartFacts>> facts;
  for (const auto& id : ids) {  // every computing peer keeps the windows: it may coordinate next
    if (const std::optional<ReadyEntry> ref = readiness_.Reference(id, own)) {
      facts.emplace_back(id, FactsLocked(id, *ref, own, now));
    }
  }
  std::erase_if(gather_, [&](const auto& g) { return ids.count(g.first) == 0; });
  if (running_ || worker_.queued() > 0 || !CoordinatorLocked()) return;
  for (const auto& [id, e] : entries_) {
    if (e.phase == Phase::kStarting || e.phase == Phase::kRunning) return;
  }
  for (const auto& [id, f] : facts) {  // in id order: the documented start order
    const StartPlan plan = PlanStart(f);
    if (!plan.start) continue;
    const std::optional<ReadyEntry> ref = readiness_.Reference(id, own);
    const uint64_t session = NewSessionId();
    if (session == 0) {
      log_->error("auction {}: the system CSPRNG failed; cannot draw a session id", id);
      return;
    }
    const std::vector<std::string> among = ParticipantIds(mesh_.fleet(), plan.participants);
    std::vector<std::string> left_out;  // robots only: a helper is never waited for
    for (int p = 0; p < mesh_.parties(); ++p) {
      if (f.robot[p] && !InSet(plan.participants, p)) {
        left_out.push_back(f.ids[p] + (f.live[p] ? " (not ready)" : " (link down)"));
      }
    }
    log_->info("auction {}: starting it as session {:016x}{} among {} ({} peers){}", id,
               session, f.attempt > 0 ? " (attempt " + std::to_string(f.attempt + 1) + ")" : "",
               Join(among), among.size(),
               left_out.empty() ? "" : "; left out: " + Join(left_out));
    StartMessage st{id, session, ref->tasks, ref->value_bits, ref->task_hash};
    st.attempt = f.attempt;
    st.participants = plan.participants;
    BroadcastControlLocked(st);
    HandleStartLocked(self_, st);
    return;
  }
}

void FleetService::HandleStartLocked(int from, const StartMessage& st) {
  const int n = mesh_.parties();
  const std::string& sender = mesh_.fleet()[from];
  // Any computing peer may start (the least live one does): two that both think they
  // coordinate cannot both run an id, since each start needs the quorum and a robot takes one
  // start per id at a time (doc/daemon.md, "Participants").
  std::string bad;
  if (!Computes(from)) bad = "it does not compute";
  if (bad.empty() && n < 64 && (st.participants >> n) != 0) bad = "it names unknown participants";
  if (bad.empty() && !InSet(st.participants, from)) bad = "it leaves out its sender";
  int robots_in = 0, members_in = 0;
  for (int p = 0; p < n && bad.empty(); ++p) {
    if (InSet(st.participants, p) && mesh_roles_[p] == PeerRole::kRobot) ++robots_in;
    if (!order_.committee.empty() && Computes(p) && InSet(st.participants, p)) ++members_in;
  }
  if (bad.empty() && order_.committee.empty() && robots_in < quorum_) {
    bad = std::to_string(robots_in) + " robots take part, below the quorum of " +
          std::to_string(quorum_);
  }
  if (bad.empty() && !order_.committee.empty() && members_in < committee_quorum_) {
    bad = std::to_string(members_in) + " committee members take part, below the " +
          std::to_string(committee_quorum_) + " needed";
  }
  if (!bad.empty()) {
    log_->warn("peer {}: sent a start for auction {} that this daemon ignores: {}", sender,
               st.auction, bad);
    return;
  }
  RecordStartLocked(st);
  if (!InSet(st.participants, self_)) {
    LeftOutLocked(st);
    return;
  }
  if (declines_.Declined(st.session, nullptr)) return;  // a robot already declined it
  std::string down;  // a participant's link that is down: set-up could not reach that peer
  for (int i = 0; i < n; ++i) {
    if (i != self_ && InSet(st.participants, i) && mesh_.Linked(i) && !mesh_.IsUp(i) &&
        down.empty()) {
      down = mesh_.fleet()[i];
    }
  }
  StartView here;
  here.ended = results_.Find(st.auction) != nullptr || used_ids_.Contains(st.auction);
  auto found = entries_.find(st.auction);
  if (found != entries_.end()) {
    here.live = true;
    here.waiting = found->second.phase == Phase::kWaiting;
    here.tasks = found->second.tasks;
    here.task_hash = found->second.hash;
    here.value_bits = found->second.value_bits;
  }
  std::string why = StartRefusal(st, here, robot_, shutting_down_, down,
                                 config_.auction.value_bits);
  if (why.empty() && robot_ && found->second.attempt != st.attempt) {
    why = "it is at attempt " + std::to_string(found->second.attempt + 1) + " here, not " +
          std::to_string(st.attempt + 1);
  }
  if (!why.empty()) {
    log_->info("auction {}: declining the start of session {:016x}: {}", st.auction, st.session,
               why);
    declines_.Record(st.session, config_.self_id);
    own_declines_.push_back(DeclineMessage{st.auction, st.session});
    if (own_declines_.size() > kMaxOwnDeclines) own_declines_.pop_front();
    BroadcastControlLocked(own_declines_.back());
    return;
  }
  Entry& e = entries_[st.auction];
  if (!robot_) {
    e.tasks = st.tasks;
    e.value_bits = st.value_bits;
    e.hash = st.task_hash;
    e.attempt = st.attempt;
  }
  e.phase = Phase::kStarting;
  e.session = st.session;
  e.participants = st.participants;
  AuctionJob job{st.auction, st.session, st.tasks, st.value_bits, st.task_hash, std::move(e.row)};
  job.attempt = st.attempt;
  job.participants = st.participants;
  worker_.Push(std::move(job));
  e.row.clear();
  BroadcastReadyLocked();
  ChangedLocked();
}

void FleetService::RecordStartLocked(const StartMessage& st) {
  const bool fresh = started_.insert_or_assign(st.auction, st).second;
  if (fresh) started_order_.push_back(st.auction);
  while (started_order_.size() > kMaxStartRecords) {
    started_.erase(started_order_.front());
    started_order_.pop_front();
  }
}

std::string FleetService::MissedReason(const std::string& id, const StartRecord& rec) const {
  return "auction " + id + " started without this robot (attempt " +
         std::to_string(rec.attempt + 1) + ", among " +
         Join(ParticipantIds(mesh_.fleet(), rec.participants)) + ")";
}

void FleetService::LeftOutLocked(const StartMessage& st) {
  auto it = entries_.find(st.auction);
  if (!robot_ || it == entries_.end()) return;
  const std::string why = MissedReason(st.auction, st);
  if (it->second.phase != Phase::kWaiting) {
    it->second.missed = why;  // its own run fails; then it is final (CompleteLocked)
    return;
  }
  log_->warn("{}", why);
  AuctionResult r;
  r.state = AuctionResult::State::kMissed;
  r.reason = why;
  r.participants = ParticipantIds(mesh_.fleet(), st.participants);
  r.attempts = it->second.attempt;
  FinalizeLocked(st.auction, std::move(r));
  BroadcastReadyLocked();
}

}  // namespace privauctiond::fleet_detail
