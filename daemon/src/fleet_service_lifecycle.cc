// The fleet's AuctionService, its moving parts: control messages from the mesh (readiness,
// starts, declines), the coordinator's choice of the next auction, results and their expiry, the
// tick and the worker thread (fleet_service_impl.h; doc/daemon.md "Auction lifecycle").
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
      readiness_.ClearPeer(peer);  // it says again what it is ready for when it is back
      // Committee mode: a member hears from a client only at the input and the output.
      if (!client_ && !order_.member(order_.to_core[peer]) && running_transport_ != nullptr &&
          !in_setup_) {
        log_->warn("auction {}: committee client {} lost mid-auction; aborting it",
                   running_ ? *running_ : std::string("?"), mesh_.fleet()[peer]);
        running_transport_->PeerLost(order_.to_core[peer]);
      }
    }
    MaybeStartLocked();
    ChangedLocked();
  }
  Flush();
}

void FleetService::HandleReadyLocked(int from, const ReadyMessage& r) {
  readiness_.SetPeer(from, r);
  MaybeStartLocked();
  ChangedLocked();
}

void FleetService::HandleStartLocked(int from, const StartMessage& st) {
  if (from != coordinator_) {
    log_->warn("peer {}: sent a start for auction {} but is not the coordinator ({})",
               mesh_.fleet()[from], st.auction, mesh_.fleet()[coordinator_]);
    return;
  }
  if (declines_.Declined(st.session, nullptr)) return;  // a robot already declined it
  std::string down;  // a link of this daemon that is down: set-up could not reach that peer
  for (int i = 0; i < mesh_.parties(); ++i) {
    if (i != mesh_.self_index() && mesh_.Linked(i) && !mesh_.IsUp(i) && down.empty()) {
      down = mesh_.fleet()[i];
    }
  }
  StartView here;
  here.ended = results_.Find(st.auction) != nullptr || used_ids_.Contains(st.auction);
  if (auto it = entries_.find(st.auction); it != entries_.end()) {
    here.live = true;
    here.waiting = it->second.phase == Phase::kWaiting;
    here.tasks = it->second.tasks;
    here.task_hash = it->second.hash;
    here.value_bits = it->second.value_bits;
  }
  const std::string why = StartRefusal(st, here, robot_, shutting_down_, down,
                                       config_.auction.value_bits);
  if (!why.empty()) {
    log_->info("auction {}: declining the start of session {:016x}: {}", st.auction, st.session,
               why);
    declines_.Record(st.session, config_.self_id);
    own_declines_.push_back(DeclineMessage{st.auction, st.session});
    if (own_declines_.size() > kMaxOwnDeclines) own_declines_.pop_front();
    BroadcastControlLocked(own_declines_.back());
    return;
  }
  if (!robot_) {
    Entry& e = entries_[st.auction];
    e.tasks = st.tasks;
    e.value_bits = st.value_bits;
    e.hash = st.task_hash;
  }
  Entry& e = entries_[st.auction];
  e.phase = Phase::kStarting;
  e.session = st.session;
  jobs_.push_back(AuctionJob{st.auction, st.session, st.tasks, st.value_bits, st.task_hash,
                             std::move(e.row)});
  e.row.clear();
  cv_.notify_all();
  BroadcastReadyLocked();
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
  if (running_session_ == d.session && in_setup_ && running_transport_ != nullptr) {
    running_transport_->Cancel();  // the set-up cannot succeed; end it now
  }
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    if (it->session == d.session) {
      RestoreLocked(*it);
      it = jobs_.erase(it);
    } else {
      ++it;
    }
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

void FleetService::MaybeStartLocked() {
  if (self_ != coordinator_ || shutting_down_ || running_ || !jobs_.empty()) return;
  for (const auto& [id, e] : entries_) {
    if (e.phase == Phase::kStarting || e.phase == Phase::kRunning) return;
  }
  if (!AllLinksUp()) return;
  for (const auto& id : KnownWaitingIdsLocked()) {  // in id order: the documented start order
    const std::optional<ReadyEntry> ref = ReferenceLocked(id);
    if (!ref || !NotReadyLocked(*ref).empty()) continue;
    const uint64_t session = NewSessionId();
    if (session == 0) {
      log_->error("auction {}: the system CSPRNG failed; cannot draw a session id", id);
      return;
    }
    log_->info("auction {}: every robot is ready; starting it as session {:016x}", id, session);
    const StartMessage st{id, session, ref->tasks, ref->value_bits, ref->task_hash};
    BroadcastControlLocked(st);
    HandleStartLocked(self_, st);
    return;
  }
}

// ---------------------------------------------------------------- readiness

ReadyMessage FleetService::ReadySetLocked() const {
  ReadyMessage m;
  for (const auto& [id, e] : entries_) {
    if (robot_ && e.phase == Phase::kWaiting) {
      m.entries.push_back(ReadyEntry{id, e.tasks, e.value_bits, e.hash});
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

bool FleetService::AllLinksUp() const {
  // The transport's view, not the mesh's: a peer's readiness can arrive on its link before the
  // link change reaches the transport, and an auction started then would find the link lost.
  for (int p = 0; p < mesh_.parties(); ++p) {
    if (p != self_ && mesh_.Linked(p) && !transport_.LinkUp(p)) return false;
  }
  return true;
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
}

void FleetService::FinalizeLocked(const std::string& id, AuctionResult r) {
  auto it = entries_.find(id);
  if (it != entries_.end()) {
    WipeRow(it->second.row);
    entries_.erase(it);
  }
  used_ids_.Remember(id);
  DeferLocked(results_.Put(id, std::move(r), Clock::now()));
  ChangedLocked();
}

void FleetService::ExpireLocked(Clock::time_point now) {
  results_.Expire(now, config_.results.keep,
                  static_cast<size_t>(std::max(0, config_.results.keep_count)));
}

void FleetService::CompleteLocked(AuctionJob& job, const AuctionRunReport& rep) {
  auto it = entries_.find(job.auction);
  std::string who;
  if (rep.setup_failed && declines_.Declined(job.session, &who) && !shutting_down_) {
    log_->info("auction {}: start of session {:016x} cancelled ({} declined it); waiting again",
               job.auction, job.session, who);
    RestoreLocked(job);
    return;
  }
  AuctionResult r;
  LastAuction last{job.auction, "finished", rep.iterations, rep.rounds, rep.bytes_sent,
                   rep.duration_ms, {}};
  last.value_bits = rep.value_bits;
  last.prf_bytes = rep.prf_bytes;
  last.prg_bytes = rep.prg_bytes;
  if (rep.status.ok()) {
    const Entry& e = it->second;
    if (rep.task) {
      r.state = AuctionResult::State::kAssigned;
      r.task = *rep.task;
      if (*rep.task >= 0 && static_cast<size_t>(*rep.task) < e.names.size()) {
        r.task_name = e.names[*rep.task];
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
               "prf {} bytes, prg {} bytes)",
               job.auction, rep.iterations, range, rep.rounds, rep.bytes_sent, rep.duration_ms,
               rep.variants, rep.prf_bytes, rep.prg_bytes);
  } else {
    r.state = AuctionResult::State::kAborted;
    r.reason = shutting_down_ ? "daemon stopping" : rep.reason;
    last.state = "aborted";
    last.reason = r.reason;
    const auto& info = rep.status.abort_info();
    auto id = [&](int core) {
      return core >= 0 && core < static_cast<int>(order_.ids.size()) ? order_.ids[core]
                                                                     : std::string("none");
    };
    log_->warn("auction {}: aborted: {} (cause {}, culprit {}, reported by {}; {} rounds, "
               "{:.1f} ms)",
               job.auction, r.reason,
               info ? privauction::StatusCodeName(info->cause)
                    : privauction::StatusCodeName(rep.status.code()),
               id(rep.culprit_core), id(info ? info->reporter : -1), rep.rounds, rep.duration_ms);
  }
  WipeRow(job.row);
  last_ = last;
  if (it != entries_.end()) FinalizeLocked(job.auction, r);
}

// ---------------------------------------------------------------- threads

void FleetService::Flush() {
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
      r.reason = "submit timeout (" + std::to_string(timeouts_.submit.count()) +
                 " s): robots never ready: " +
                 (missing.empty() && client_
                      ? "not known here (a committee client hears only the committee; see "
                        "privauctionctl status on a member)"
                      : Join(missing)) +
                 clash;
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

std::string FleetService::LinkError(int core) const {
  if (core < 0 || core >= static_cast<int>(order_.to_mesh.size())) return std::string();
  const int mesh_index = order_.to_mesh[core];
  const auto links = mesh_.Links();
  return mesh_index >= 0 && mesh_index < static_cast<int>(links.size())
             ? links[mesh_index].last_error
             : std::string();
}

void FleetService::WorkerLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    cv_.wait(lock, [&] { return worker_stop_ || !jobs_.empty(); });
    if (jobs_.empty()) return;
    AuctionJob job = std::move(jobs_.front());
    jobs_.pop_front();
    auto it = entries_.find(job.auction);
    if (it == entries_.end()) {
      WipeRow(job.row);
      continue;
    }
    it->second.phase = Phase::kRunning;
    running_ = job.auction;
    running_session_ = job.session;
    OrderedTransport ordered(transport_, order_, job.session, stash_);
    running_transport_ = &ordered;
    in_setup_ = true;
    const TimeoutConfig timeouts = timeouts_;
    ChangedLocked();
    lock.unlock();
    Flush();
    log_->info("auction {}: started (session {:016x}; {} robots, {} helpers, {} tasks)",
               job.auction, job.session, order_.robots, order_.helpers, job.tasks);
    const AuctionRunReport rep =
        RunFleetAuction(ordered, order_, config_.auction, timeouts, job, in_setup_,
                        [this](int core) { return LinkError(core); },
                        [&] { log_->debug("auction {}: session set up", job.auction); });
    lock.lock();
    running_transport_ = nullptr;
    running_.reset();
    running_session_ = 0;
    CompleteLocked(job, rep);
    MaybeStartLocked();
    lock.unlock();
    Flush();
    ReturnFreeMemory();
    lock.lock();
  }
}

}  // namespace privauctiond::fleet_detail
