// The fleet's AuctionService, its moving parts: control messages from the mesh (readiness,
// declines; starts are in fleet_service_start.cc), results, retries and their expiry, the tick
// and what the worker thread runs (fleet_service_impl.h; doc/daemon.md "Auction lifecycle").
#include <boost/asio/post.hpp>

#include "fleet_service_impl.h"

// Under AddressSanitizer the heap is the sanitizer's, not glibc's: there glibc's malloc_trim
// sets up arenas no thread attached to, and glibc aborts at a thread's exit
// ("__malloc_arena_thread_freeres: a->attached_threads > 0", FleetServiceTest under ASan).
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)  // __GLIBC__: any libc header, above
#define PRIVAUCTIOND_TRIM_HEAP 1
#include <malloc.h>  // malloc_trim
#endif

namespace privauctiond::fleet_detail {

namespace {

// "; this daemon's link to it: ERROR" when this daemon saw the culprit's loss itself (journal
// only: the agreed reason is the same on every party).
std::string LinkNote(const AuctionRunReport& rep) {
  return rep.culprit_link_error.empty() ? std::string()
                                        : "; this daemon's link to it: " + rep.culprit_link_error;
}

// After an auction (finished or aborted): gives the heap's free memory back to the system.
// Without it glibc keeps the auction's peak (its share vectors and parked frames, freed by now)
// in the arenas of the worker and io threads, and an idle daemon stays at that size until the
// next auction (doc/daemon.md, "Memory, not disk").
void ReturnFreeMemory() {
#if defined(PRIVAUCTIOND_TRIM_HEAP)
  malloc_trim(0);
#endif
}

}  // namespace

// ---------------------------------------------------------------- mesh side

void FleetService::OnMeshFrame(int peer, net::LinkFrame frame) {
  if (frame.type != net::LinkFrameType::kControl) {
    transport_.OnMeshFrame(peer, std::move(frame));
    return;
  }
  privauction::Result<ControlMessage> m = DecodeControl(frame.payload);
  if (!m.ok()) {
    log_->warn("peer {}: {}", mesh_.fleet()[peer], m.status().message());
    mesh_.Disconnect(peer, "out of protocol: " + m.status().message());
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (auto* r = std::get_if<ReadyMessage>(&*m)) HandleReadyLocked(peer, *r);
    if (auto* s = std::get_if<StartMessage>(&*m)) HandleStartLocked(peer, *s);
    if (auto* d = std::get_if<DeclineMessage>(&*m)) HandleDeclineLocked(peer, *d);
  }
  Flush();
}

void FleetService::OnLinkState(int peer, bool up) {
  transport_.OnLinkState(peer, up);
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (up) {
      SendControlLocked(peer, ReadySetLocked());
      for (const DeclineMessage& d : own_declines_) SendControlLocked(peer, d);
    } else {
      // It says again what it is ready for when it is back. Committee mode: a client lost
      // after it dealt its row ends nothing; the members finish and its output is dropped
      // (Engine::SendClientOutputs).
      readiness_.ClearPeer(peer);
    }
    MaybeStartLocked();
    ChangedLocked();
  }
  Flush();
}

void FleetService::HandleReadyLocked(int from, const ReadyMessage& r) {
  readiness_.SetPeer(from, r);
  if (mesh_roles_[from] == PeerRole::kRobot && Computes(self_)) {
    for (const ReadyEntry& e : r.entries) {
      auto rec = started_.find(e.auction);
      if (rec != started_.end() && rec->second.attempt >= e.attempt &&
          !InSet(rec->second.participants, from) && InSet(rec->second.participants, self_)) {
        SendControlLocked(from, rec->second);  // it missed that start: it ends as missed
      }
    }
  }
  MaybeStartLocked();
  ChangedLocked();
}

void FleetService::HandleDeclineLocked(int from, const DeclineMessage& d) {
  const std::string& who = mesh_.fleet()[from];
  log_->info("auction {}: peer {} declined session {:016x}", d.auction, who, d.session);
  if (!declines_.Declined(d.session, nullptr) && !client_ && !order_.member(order_.to_core[from])) {
    // Committee mode: the other clients cannot hear this client; a member passes it on.
    for (int p = 0; p < mesh_.parties(); ++p) {
      if (p != self_ && p != from && !order_.member(order_.to_core[p])) SendControlLocked(p, d);
    }
  }
  declines_.Record(d.session, who);
  if (running_session_ == d.session && progress_.in_setup && running_transport_ != nullptr) {
    running_transport_->Cancel();  // the set-up cannot succeed; end it now
  }
  for (AuctionJob& job :
       worker_.Take([&](const AuctionJob& j) { return j.session == d.session; })) {
    RestoreLocked(job);
  }
}

// A start that was declined somewhere: back to waiting (a helper forgets it).
void FleetService::RestoreLocked(AuctionJob& job) {
  auto it = entries_.find(job.auction);
  if (it == entries_.end()) return;
  if (robot_ && !shutting_down_) {
    it->second.phase = Phase::kWaiting;
    it->second.session = 0;
    it->second.row = std::move(job.row);
    job.row.clear();
  } else if (!robot_) {
    entries_.erase(it);
  }
  BroadcastReadyLocked();
  MaybeStartLocked();
  ChangedLocked();
}

// ---------------------------------------------------------------- readiness

ReadyMessage FleetService::ReadySetLocked() const {
  ReadyMessage m;
  for (const auto& [id, e] : entries_) {
    if (robot_ && e.phase == Phase::kWaiting) {
      m.entries.push_back(ReadyEntry{id, e.tasks, e.value_bits, e.hash, e.attempt});
    }
  }
  return m;
}

void FleetService::SendControlLocked(int peer, const ControlMessage& m) {
  const Bytes payload = EncodeControl(m);
  mesh_.Send(peer, std::make_shared<const Bytes>(net::EncodeLinkFrame(
                       net::LinkFrameType::kControl, 0, 0, static_cast<uint32_t>(self_),
                       payload.data(), payload.size())));
}

void FleetService::BroadcastControlLocked(const ControlMessage& m) {
  for (int p = 0; p < mesh_.parties(); ++p) {
    if (p != self_ && mesh_.Linked(p)) SendControlLocked(p, m);
  }
}

ReadySet FleetService::OwnSetLocked() const {
  ReadySet own;
  for (auto& e : ReadySetLocked().entries) own[e.auction] = e;
  return own;
}

// Every id waiting here or announced by a robot, unless it has started or ended here.
std::set<std::string> FleetService::KnownWaitingIdsLocked() const {
  std::set<std::string> ids;
  for (const auto& [id, e] : entries_) {
    if (e.phase == Phase::kWaiting) ids.insert(id);
  }
  for (const auto& id : readiness_.AnnouncedIds()) {
    auto it = entries_.find(id);
    if ((it == entries_.end() || it->second.phase == Phase::kWaiting) && !used_ids_.Contains(id)) {
      ids.insert(id);
    }
  }
  return ids;
}

// ---------------------------------------------------------------- results

void FleetService::ResolveWaitersLocked(const std::string& id, const AuctionResult& r) {
  DeferLocked(results_.waiters().Resolve(id, r));
  AuctionEvent e;
  e.kind = AuctionEvent::Kind::kResult;
  e.auction = id;
  e.result = r;
  EmitLocked(e);
}

void FleetService::EmitLocked(const AuctionEvent& e) {
  for (const auto& [handle, on_event] : watchers_) {
    deferred_.push_back([on_event, e] { on_event(e); });
  }
}

void FleetService::FinalizeLocked(const std::string& id, AuctionResult r) {
  auto it = entries_.find(id);
  if (it != entries_.end()) {
    WipeRow(it->second.row);
    entries_.erase(it);
  }
  used_ids_.Remember(id);
  AuctionEvent e;
  e.kind = AuctionEvent::Kind::kResult;
  e.auction = id;
  e.result = r;
  EmitLocked(e);
  DeferLocked(results_.Put(id, std::move(r), Clock::now()));
  ChangedLocked();
}

void FleetService::ExpireLocked(Clock::time_point now) {
  results_.Expire(now, config_.results.keep,
                  static_cast<size_t>(std::max(0, config_.results.keep_count)));
}

std::string FleetService::BelowQuorumLocked() const {
  int robots = 0, members = 0, computing = 0;
  for (int p = 0; p < mesh_.parties(); ++p) {
    if (!Live(p) || (p != self_ && !mesh_.Linked(p))) continue;
    robots += mesh_roles_[p] == PeerRole::kRobot ? 1 : 0;
    members += !order_.committee.empty() && Computes(p) ? 1 : 0;
    computing += Computes(p) ? 1 : 0;
  }
  if (order_.committee.empty() && robots < quorum_) {
    return "below the quorum: " + std::to_string(robots) + " of " +
           std::to_string(registered_robots_) + " robots linked, quorum " +
           std::to_string(quorum_);
  }
  if (!order_.committee.empty() && members < committee_quorum_) {
    return "below the quorum: " + std::to_string(members) + " of " +
           std::to_string(order_.committee.size()) + " committee members linked, " +
           std::to_string(committee_quorum_) + " needed";
  }
  if (order_.committee.empty() && computing < 3) {
    return "only " + std::to_string(computing) + " computing peers linked (3 are needed)";
  }
  return "";
}

bool FleetService::RetryLocked(AuctionJob& job, const AuctionRunReport& rep,
                               std::string* final_note) {
  auto it = entries_.find(job.auction);
  if (!rep.retryable || shutting_down_ || it == entries_.end() || !it->second.missed.empty()) {
    return false;
  }
  Entry& e = it->second;
  const std::string what = "attempt " + std::to_string(job.attempt + 1) + ": " + rep.reason;
  if (job.attempt + 1 >= kMaxAttempts) {
    log_->warn("auction {}: {}; that was the last of {} attempts", job.auction, what,
               kMaxAttempts);
    *final_note = "; the last of " + std::to_string(kMaxAttempts) + " attempts";
    return false;
  }
  // The survivors cannot run it again now: final (its robots submit again under a new id).
  if (const std::string below = BelowQuorumLocked(); !below.empty()) {
    *final_note = "; not run again: " + below;
    for (const auto& earlier : e.retries) *final_note += "; " + earlier;
    return false;
  }
  log_->warn("auction {}: {}{}; no output was given anywhere, so it runs again among the "
             "survivors (attempt {})",
             job.auction, what, LinkNote(rep), job.attempt + 2);
  AuctionEvent retried;
  retried.kind = AuctionEvent::Kind::kRetried;
  retried.auction = job.auction;
  retried.attempt = job.attempt + 1;
  retried.reason = rep.reason;
  EmitLocked(retried);
  if (!robot_) {
    entries_.erase(it);  // a helper takes the next attempt's start afresh
  } else {
    e.retries.push_back(what);
    e.phase = Phase::kWaiting;
    e.session = 0;
    e.participants = 0;
    e.attempt = job.attempt + 1;
    e.row = std::move(job.row);
    job.row.clear();
    // Time for the survivors to gather again, even when the submit timeout is near.
    e.deadline = std::max(e.deadline,
                          Clock::now() + config_.auction.gather + std::chrono::seconds(5));
  }
  BroadcastReadyLocked();
  ChangedLocked();
  return true;
}

void FleetService::CompleteLocked(AuctionJob& job, const AuctionRunReport& rep) {
  std::string who;
  if (rep.setup_failed && declines_.Declined(job.session, &who) && !shutting_down_) {
    log_->info("auction {}: start of session {:016x} cancelled ({} declined it); waiting again",
               job.auction, job.session, who);
    RestoreLocked(job);
    return;
  }
  std::string final_note;  // why a run that could have been retried was not
  if (!rep.status.ok() && RetryLocked(job, rep, &final_note)) return;
  auto it = entries_.find(job.auction);
  const PartyOrder order = OrderOf(job);
  AuctionResult r;
  r.participants = ParticipantIds(mesh_.fleet(), job.participants);
  r.attempts = job.attempt + 1;
  LastAuction last;
  last.id = job.auction;
  last.state = "finished";
  last.iterations = rep.iterations;
  last.rounds = rep.rounds;
  last.bytes_sent = rep.bytes_sent;
  last.duration_ms = rep.duration_ms;
  last.value_bits = rep.value_bits;
  last.prf_bytes = rep.prf_bytes;
  last.prg_bytes = rep.prg_bytes;
  last.participants = ParticipantIds(mesh_.fleet(), job.participants);
  const int computing = order.committee.empty() ? order.parties()
                                                : static_cast<int>(order.committee.size());
  last.threshold = (computing - 1) / 2;
  last.attempts = job.attempt + 1;
  if (rep.status.ok()) {
    if (rep.task) {
      r.state = AuctionResult::State::kAssigned;
      r.task = *rep.task;
      if (it != entries_.end() && *rep.task >= 0 &&
          static_cast<size_t>(*rep.task) < it->second.names.size()) {
        r.task_name = it->second.names[*rep.task];
      }
    } else {
      r.state = AuctionResult::State::kUnassigned;  // also every helper's result
    }
    // A committee client does not learn a derived range (the members do).
    const std::string range =
        rep.value_bits > 0 ? " at value_bits " + std::to_string(rep.value_bits) +
                                 (job.value_bits == kDerivedValueBits ? " (derived)" : "")
                           : " at the range the committee derived";
    log_->info("auction {}: finished ({} iterations{}, {} rounds, {} bytes sent, {:.1f} ms; {}; "
               "prf {} bytes, prg {} bytes; among {} peers, t = {}{})",
               job.auction, rep.iterations, range, rep.rounds, rep.bytes_sent, rep.duration_ms,
               rep.variants, rep.prf_bytes, rep.prg_bytes, last.participants.size(),
               last.threshold,
               job.attempt > 0 ? ", attempt " + std::to_string(job.attempt + 1) : "");
  } else if (it != entries_.end() && !it->second.missed.empty() && !shutting_down_) {
    r.state = AuctionResult::State::kMissed;
    r.reason = it->second.missed;
    last.state = "missed";
    last.reason = r.reason;
    log_->warn("{}", r.reason);
  } else {
    r.state = AuctionResult::State::kAborted;
    r.reason = shutting_down_ ? "daemon stopping" : rep.reason + final_note;
    last.state = "aborted";
    last.reason = r.reason;
    const auto& info = rep.status.abort_info();
    auto id = [&](int core) {
      return core >= 0 && core < order.parties() ? order.ids[core] : std::string("none");
    };
    log_->warn("auction {}: aborted: {} (cause {}, culprit {}, reported by {}{}; {} iterations, "
               "{} rounds, {} bytes sent, {:.1f} ms{})",
               job.auction, r.reason,
               info ? privauction::StatusCodeName(info->cause)
                    : privauction::StatusCodeName(rep.status.code()),
               id(rep.culprit_core), id(info ? info->reporter : -1), LinkNote(rep),
               rep.iterations, rep.rounds, rep.bytes_sent, rep.duration_ms,
               rep.retryable ? "" : "; final: outputs may have begun, or not a lost peer");
  }
  WipeRow(job.row);
  last_ = last;
  if (it != entries_.end()) FinalizeLocked(job.auction, r);
}

PartyOrder FleetService::OrderOf(const AuctionJob& job) const {
  return PartyOrder::Among(mesh_.fleet(), mesh_roles_, config_.auction.committee,
                           SetBits(job.participants, mesh_.parties()));
}

// ---------------------------------------------------------------- threads

void FleetService::Flush() {
  std::lock_guard<std::recursive_mutex> serial(flush_mu_);
  std::vector<std::function<void()>> run;
  std::function<void()> changed;
  {
    std::lock_guard<std::mutex> lock(mu_);
    run.swap(deferred_);
    if (change_pending_) {
      change_pending_ = false;
      changed = changed_;
    }
  }
  for (auto& f : run) f();
  if (changed) changed();
}

void FleetService::ArmTick() {
  tick_.expires_after(kTick);
  tick_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) Tick();
  });
}

void FleetService::Tick() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (shutting_down_) return;
    const auto now = Clock::now();
    std::vector<std::pair<std::string, AuctionResult>> timed_out;
    for (auto& [id, e] : entries_) {
      if (!robot_ || e.phase != Phase::kWaiting || now < e.deadline) continue;
      const ReadyEntry own{id, e.tasks, e.value_bits, e.hash};
      std::vector<std::string> missing;
      for (const auto& p : NotReadyLocked(own)) {
        if (p != config_.self_id) missing.push_back(p);
      }
      // A robot that announced the id with another task list or value range is named as such.
      std::string clash;
      if (std::string robot; auto other = readiness_.Clash(own, &robot)) {
        clash = other->tasks != e.tasks || other->task_hash != e.hash
                    ? "; " + robot + " announced another task list"
                    : "; " + robot + " announced value_bits " +
                          ValueBitsText(other->value_bits) + ", this robot " +
                          ValueBitsText(e.value_bits);
      }
      AuctionResult r;
      r.state = AuctionResult::State::kAborted;
      r.reason = "submit timeout (" + std::to_string(timeouts_.submit.count()) + " s; " +
                 (order_.committee.empty()
                      ? "quorum " + std::to_string(quorum_) + " of " +
                            std::to_string(registered_robots_) + " robots"
                      : std::to_string(committee_quorum_) + " of " +
                            std::to_string(order_.committee.size()) +
                            " committee members needed") +
                 "): robots never ready: " +
                 (missing.empty() && client_
                      ? "not known here (a committee client hears only the committee; see "
                        "privauctionctl status on a member)"
                      : Join(missing)) +
                 clash;
      for (const auto& earlier : e.retries) r.reason += "; " + earlier;
      log_->warn("auction {}: aborted: {}", id, r.reason);
      timed_out.emplace_back(id, std::move(r));
    }
    for (auto& [id, r] : timed_out) FinalizeLocked(id, std::move(r));
    if (!timed_out.empty()) BroadcastReadyLocked();
    ExpireLocked(now);
    MaybeStartLocked();
  }
  Flush();
  LogLongWait();
  ArmTick();
}

void FleetService::LogLongWait() {
  const std::optional<PeerWait> w = CurrentWait();
  if (!w || w->waited_s < std::chrono::duration<double>(kWaitLogAfter).count()) return;
  const auto now = Clock::now();
  std::pair<uint64_t, std::string> key{w->step, w->peer};
  if (key == wait_logged_ && now - wait_logged_at_ < kWaitLogEvery) return;
  wait_logged_ = std::move(key);
  wait_logged_at_ = now;
  std::string auction;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (running_) auction = *running_;
  }
  log_->info("auction {}: {}", auction, DescribeWait(*w));
}

void FleetService::LogSetUp(const AuctionJob& job) const {
  const uint64_t rounds = progress_.rounds_per_iteration, bytes = progress_.bytes_per_iteration;
  if (rounds == 0) {
    log_->info("auction {}: session set up", job.auction);
    return;
  }
  const int robots = OrderOf(job).robots;
  const int fixed = config_.auction.fixed_iterations;
  // The cost model counts the checks of malicious mode too (iteration_cost.cc).
  const bool malicious = config_.auction.security == privauction::Security::kMalicious;
  // Past 12 computing peers the randomness is interactive, and malicious mode builds its masks
  // from verified bits: an operator reading the figures should know why they grew.
  const bool prss = FleetUsesPrss(OrderOf(job));
  log_->info("auction {}: session set up; {} robots x {} tasks, per iteration {} rounds and "
             "{:.2f} MB per computing peer (cost model{}{}){}",
             job.auction, robots, job.tasks, rounds, static_cast<double>(bytes) / 1e6,
             malicious ? ", security malicious" : "",
             prss ? "" : ", interactive randomness",
             fixed > 0 ? fmt::format("; {} fixed iterations: about {} rounds, {:.1f} MB in all",
                                     fixed, rounds * static_cast<uint64_t>(fixed),
                                     static_cast<double>(bytes) * fixed / 1e6)
                       : std::string("; the iteration count depends on the rows"));
}

std::string FleetService::LinkError(const PartyOrder& order, int core) const {
  if (core < 0 || core >= static_cast<int>(order.to_mesh.size())) return std::string();
  const int mesh_index = order.to_mesh[core];
  const auto links = mesh_.Links();
  return mesh_index >= 0 && mesh_index < static_cast<int>(links.size())
             ? links[mesh_index].last_error
             : std::string();
}

void FleetService::RunJob(AuctionJob& job) {
  std::unique_lock<std::mutex> lock(mu_);
  auto it = entries_.find(job.auction);
  if (it == entries_.end()) return;  // ended while queued (the worker wipes the row)
  if (declines_.Declined(job.session, nullptr)) {
    // Declined after the worker took it from its queue, before it got here.
    RestoreLocked(job);
    lock.unlock();
    Flush();
    return;
  }
  it->second.phase = Phase::kRunning;
  running_ = job.auction;
  running_session_ = job.session;
  const PartyOrder order = OrderOf(job);
  OrderedTransport ordered(transport_, order, job.session, stash_);
  running_transport_ = &ordered;
  progress_.Reset();
  running_since_ = Clock::now();
  const TimeoutConfig timeouts = timeouts_;
  AuctionEvent started;
  started.kind = AuctionEvent::Kind::kStarted;
  started.auction = job.auction;
  started.tasks = job.tasks;
  started.attempt = job.attempt + 1;
  started.participants = ParticipantIds(mesh_.fleet(), job.participants);
  EmitLocked(started);
  ChangedLocked();
  lock.unlock();
  Flush();
  const int computing = order.committee.empty() ? order.parties()
                                                : static_cast<int>(order.committee.size());
  log_->info("auction {}: started (session {:016x}{}; {} robots, {} helpers, {} tasks; "
             "private against any {} of the {} computing peers; among {})",
             job.auction, job.session,
             job.attempt > 0 ? ", attempt " + std::to_string(job.attempt + 1) : "",
             order.robots, order.helpers, job.tasks, (computing - 1) / 2, computing,
             Join(order.ids));
  const AuctionRunReport rep =
      RunFleetAuction(ordered, order, config_.auction, timeouts, job, progress_,
                      [this, &order](int core) { return LinkError(order, core); },
                      [&] { LogSetUp(job); }, test_hooks_.cheat);
  lock.lock();
  running_transport_ = nullptr;
  running_.reset();
  running_session_ = 0;
  CompleteLocked(job, rep);
  MaybeStartLocked();
  lock.unlock();
  Flush();
  ReturnFreeMemory();
}

}  // namespace privauctiond::fleet_detail
