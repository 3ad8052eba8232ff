// The fleet's AuctionService: construction, the API calls, shutdown (fleet_service_impl.h says
// how the pieces share the state; doc/daemon.md "Auction lifecycle" what they do).
#include "privauctiond/fleet_service.h"

#include "privauctiond/api_protocol.h"

#include <boost/asio/post.hpp>

#include "fleet_service_impl.h"
#include "privauctiond/submission_check.h"

namespace privauctiond {
namespace fleet_detail {

namespace {
AuctionSummary Summary(const std::string& id, int tasks, std::vector<std::string> not_ready,
                       int value_bits) {
  AuctionSummary s;
  s.id = id;
  s.tasks = tasks;
  s.not_ready = std::move(not_ready);
  s.value_bits = value_bits;
  return s;
}
}  // namespace

FleetService::FleetService(asio::io_context& io, net::PeerMesh& mesh, const DaemonConfig& config,
                           std::shared_ptr<spdlog::logger> log)
    : io_(io),
      mesh_(mesh),
      config_(config),
      log_(std::move(log)),
      mesh_roles_(RolesOf(mesh, config)),
      order_(PartyOrder::Make(mesh.fleet(), mesh_roles_, config.auction.committee)),
      self_(mesh.self_index()),
      client_(!order_.member(order_.to_core[mesh.self_index()])),
      robot_(config.role == PeerRole::kRobot),
      transport_(mesh, net::TlsTransport::kDefaultMaxParkedBytesPerPeer, /*attach=*/false),
      tick_(io),
      timeouts_(config.timeouts),
      readiness_(mesh.fleet(), mesh_roles_, mesh.self_index()),
      registered_robots_(order_.robots),
      quorum_(QuorumOf(config.auction, order_.robots)),
      committee_quorum_(CommitteeQuorumOf(config.auction)),
      worker_([this](AuctionJob& job) { RunJob(job); }) {
  if (client_) {
    std::vector<bool> unseen(mesh.parties());
    for (int p = 0; p < mesh.parties(); ++p) unseen[p] = p != self_ && !mesh.Linked(p);
    readiness_.SetUnseen(std::move(unseen));
  }
  mesh_.SetListener(this);
  transport_.SetProgressBound(timeouts_.progress);
  asio::post(io_, [this] { ArmTick(); });
}

FleetService::~FleetService() {
  Shutdown();
  mesh_.SetListener(nullptr);
}

// ---------------------------------------------------------------- API

std::optional<ApiError> FleetService::Submit(SubmitRequest request) {
  std::vector<int64_t> values = std::move(request.values);
  struct Wipe {
    std::vector<int64_t>& v;
    ~Wipe() { WipeRow(v); }
  } wipe{values};
  const std::string& id = request.auction;
  std::unique_lock<std::mutex> lock(mu_);
  if (shutting_down_) return Error(ApiErrorCode::kShuttingDown, "the daemon is stopping");
  if (auto bad = ValidateAuctionId(id)) return *bad;
  if (!robot_) {
    return Error(ApiErrorCode::kNotARobot,
                 "this daemon (" + config_.self_id + ") is a helper: it has no row to submit");
  }
  auto it = entries_.find(id);
  if (used_ids_.Contains(id) || results_.Find(id) != nullptr) {
    return Error(ApiErrorCode::kAuctionFinished,
                 "auction " + id + " has finished or aborted; submit again under a new id");
  }
  if (it != entries_.end()) {
    if (it->second.phase == Phase::kWaiting) {
      return Error(ApiErrorCode::kAlreadySubmitted, "auction " + id + ": already submitted");
    }
    return Error(ApiErrorCode::kAuctionRunning, "auction " + id + " has started");
  }
  if (auto rec = started_.find(id); rec != started_.end() && !InSet(rec->second.participants, self_)) {
    return Error(ApiErrorCode::kAuctionMissed, MissedReason(id, rec->second) +
                                                   "; submit again under a new id");
  }
  const int bits = request.value_bits ? *request.value_bits
                   : config_.auction.value_range == ValueRange::kDerived
                       ? kDerivedValueBits
                       : config_.auction.value_bits;
  if (auto e = CheckRow(config_.auction, bits, values, request.task_names)) return e;
  const int m = static_cast<int>(values.size());
  const std::string hash = FleetTaskListHash(m, request.task_names);
  std::string robot;
  if (auto other = readiness_.Clash(ReadyEntry{id, m, bits, hash}, &robot)) {
    if (other->tasks != m || other->task_hash != hash) {
      return Error(ApiErrorCode::kTaskListMismatch,
                   "robot " + robot + " announced another task list for auction " + id + " (" +
                       std::to_string(other->tasks) + " tasks" +
                       (other->tasks == m ? ", other names" : "") + ")");
    }
    return Error(ApiErrorCode::kValueBitsMismatch,
                 "robot " + robot + " announced value_bits " + ValueBitsText(other->value_bits) +
                     " for auction " + id + ", this submit " + ValueBitsText(bits) +
                     " (every robot of an auction must submit the same value_bits)");
  }
  size_t waiting = 0;
  for (const auto& [k, e] : entries_) waiting += e.phase == Phase::kWaiting ? 1 : 0;
  if (waiting >= kMaxWaiting) {
    return Error(ApiErrorCode::kBusy, std::to_string(waiting) +
                                          " submissions are already waiting; try again later");
  }
  Entry& e = entries_[id];
  e.tasks = m;
  e.value_bits = bits;
  e.names = std::move(request.task_names);
  e.hash = hash;
  e.row = std::move(values);
  e.deadline = Clock::now() + timeouts_.submit;
  log_->info("auction {}: submission accepted ({} tasks, value_bits {}; client pid {} uid {})",
             id, m, ValueBitsText(bits), request.client.pid, request.client.uid);
  AuctionEvent submitted;
  submitted.kind = AuctionEvent::Kind::kSubmitted;
  submitted.auction = id;
  submitted.tasks = m;
  EmitLocked(submitted);
  BroadcastReadyLocked();
  MaybeStartLocked();
  ChangedLocked();
  lock.unlock();
  Flush();
  return std::nullopt;
}

std::optional<ApiError> FleetService::Withdraw(const std::string& id) {
  std::unique_lock<std::mutex> lock(mu_);
  if (shutting_down_) return Error(ApiErrorCode::kShuttingDown, "the daemon is stopping");
  if (auto bad = ValidateAuctionId(id)) return *bad;
  if (!robot_) {
    return Error(ApiErrorCode::kNotARobot,
                 "this daemon (" + config_.self_id + ") is a helper: it holds no submission");
  }
  auto it = entries_.find(id);
  if (it == entries_.end()) {
    if (used_ids_.Contains(id)) {
      return Error(ApiErrorCode::kAuctionFinished, "auction " + id + " has finished or aborted");
    }
    return Error(ApiErrorCode::kUnknownAuction, "no submission for auction " + id);
  }
  switch (it->second.phase) {
    case Phase::kStarting:
    case Phase::kRunning:
      return Error(ApiErrorCode::kAuctionRunning,
                   "auction " + id + " has started; it can no longer be withdrawn");
    case Phase::kWaiting:
      break;
  }
  WipeRow(it->second.row);
  AuctionResult r;
  r.state = AuctionResult::State::kAborted;
  r.reason = "withdrawn";
  ResolveWaitersLocked(id, r);
  entries_.erase(it);
  log_->info("auction {}: submission withdrawn", id);
  BroadcastReadyLocked();
  ChangedLocked();
  lock.unlock();
  Flush();
  return std::nullopt;
}

std::variant<AuctionResult, ApiError> FleetService::Result(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (auto bad = ValidateAuctionId(id)) return *bad;
  if (!robot_) {
    return Error(ApiErrorCode::kNotARobot, "this daemon is a helper: it has no task of its own");
  }
  if (const AuctionResult* r = results_.Find(id)) return *r;
  if (entries_.count(id) == 0) {
    return Error(ApiErrorCode::kUnknownAuction, "this daemon holds nothing for auction " + id);
  }
  return AuctionResult{};  // pending
}

uint64_t FleetService::OnFinal(const std::string& id,
                               std::function<void(const AuctionResult&)> done) {
  std::unique_lock<std::mutex> lock(mu_);
  if (!done) return 0;
  uint64_t handle = 0;
  if (const AuctionResult* r = results_.Find(id)) {
    handle = results_.waiters().NewHandle();
    deferred_.push_back([done = std::move(done), r = *r] { done(r); });
  } else if (entries_.count(id) > 0) {
    handle = results_.waiters().Add(id, std::move(done));
  } else {
    return 0;
  }
  lock.unlock();
  Flush();
  return handle;
}

void FleetService::CancelOnFinal(uint64_t handle) {
  std::lock_guard<std::mutex> lock(mu_);
  results_.waiters().Cancel(handle);
}

uint64_t FleetService::Watch(std::function<void(const AuctionEvent&)> on_event) {
  std::lock_guard<std::mutex> lock(mu_);
  const uint64_t handle = next_watch_++;
  watchers_[handle] = std::move(on_event);
  return handle;
}

void FleetService::CancelWatch(uint64_t handle) {
  std::lock_guard<std::mutex> lock(mu_);
  watchers_.erase(handle);
}

ServiceStatus FleetService::Status() const {
  const std::vector<net::LinkInfo> links = mesh_.Links();
  std::lock_guard<std::mutex> lock(mu_);
  ServiceStatus st;
  st.self_id = config_.self_id;
  st.role = config_.role;
  if (!order_.committee.empty()) st.committee = client_ ? "client" : "member";
  for (int p = 0; p < mesh_.parties(); ++p) {
    if (p == self_) continue;
    PeerStatus ps{mesh_.fleet()[p], mesh_roles_[p], links[p].up, links[p].last_error};
    ps.linked = mesh_.Linked(p);
    if (!order_.committee.empty()) ps.committee = order_.member(order_.to_core[p]) ? 1 : 0;
    st.peers.push_back(std::move(ps));
  }
  st.quorum = quorum_;
  st.committee_quorum = committee_quorum_;
  st.committee_members = static_cast<int>(order_.committee.size());
  st.registered_robots = registered_robots_;
  st.gather_ms = config_.auction.gather.count();
  if (running_) {
    const Entry& e = entries_.at(*running_);
    st.running = Summary(*running_, e.tasks, {}, e.value_bits);
    st.running->participants = ParticipantIds(mesh_.fleet(), e.participants);
    // Committee mode: only the members among the participants compute.
    const PartyOrder among = PartyOrder::Among(mesh_.fleet(), mesh_roles_,
                                               config_.auction.committee,
                                               SetBits(e.participants, mesh_.parties()));
    const int parties = order_.committee.empty() ? among.parties()
                                                 : static_cast<int>(among.committee.size());
    st.running->threshold = (parties - 1) / 2;
    st.running->attempt = e.attempt + 1;
    st.running->retries = e.retries;
    std::optional<PeerWait> w = CurrentWait();
    if (w && w->waited_s >= 1) st.running->waiting_for = std::move(w);
    st.running->stage = progress_.in_setup ? "setup" : "auction";
    RunningProgress& pr = st.running->progress;
    pr.elapsed_s = std::chrono::duration<double>(Clock::now() - running_since_).count();
    pr.iterations = progress_.iterations.load();
    pr.rounds_per_iteration = progress_.rounds_per_iteration.load();
    pr.bytes_per_iteration = progress_.bytes_per_iteration.load();
    if (running_transport_ != nullptr) {
      pr.step = running_transport_->last_step();
      pr.bytes_sent = running_transport_->bytes_sent();
    }
    pr.max_iterations = config_.auction.fixed_iterations > 0 ? config_.auction.fixed_iterations
                                                             : config_.auction.max_iterations;
    pr.fixed = config_.auction.fixed_iterations > 0;
  }
  for (const auto& job : worker_.Queued()) {
    st.queued.push_back(Summary(job.auction, job.tasks, {}, job.value_bits));
  }
  for (const auto& id : KnownWaitingIdsLocked()) {
    const std::optional<ReadyEntry> ref = ReferenceLocked(id);
    if (!ref) continue;
    AuctionSummary s = Summary(id, ref->tasks, NotReadyLocked(*ref), ref->value_bits);
    for (int p = 0; p < mesh_.parties(); ++p) {
      if (mesh_roles_[p] == PeerRole::kRobot && p != self_ && mesh_.Linked(p) && !links[p].up) {
        s.absent.push_back(mesh_.fleet()[p]);
      }
    }
    s.ready = registered_robots_ - static_cast<int>(s.not_ready.size());
    if (auto e = entries_.find(id); e != entries_.end()) s.retries = e->second.retries;
    (s.not_ready.empty() ? st.queued : st.waiting).push_back(std::move(s));
  }
  st.last = last_;
  return st;
}

std::optional<PeerWait> FleetService::CurrentWait() const {
  const net::TlsTransport::WaitState w = transport_.Waiting();
  if (!w.waiting) return std::nullopt;
  PeerWait p;
  p.peer = w.peer_id;
  p.step = w.step;
  p.waited_s = std::chrono::duration<double>(Clock::now() - w.since).count();
  p.peer_alive = w.peer_up;
  if (w.peer_progress_known) p.peer_step = w.peer_step;
  return p;
}

void FleetService::SetChangeCallback(std::function<void()> changed) {
  std::lock_guard<std::mutex> lock(mu_);
  changed_ = std::move(changed);
}

void FleetService::UpdateTimeouts(const TimeoutConfig& timeouts) {
  std::lock_guard<std::mutex> lock(mu_);
  timeouts_ = timeouts;
  transport_.SetProgressBound(timeouts.progress);
}

void FleetService::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!shutting_down_) {
      shutting_down_ = true;
      AuctionResult stopping;
      stopping.state = AuctionResult::State::kAborted;
      stopping.reason = "daemon stopping";
      worker_.Clear();
      const bool holding = !entries_.empty() || results_.size() > 0;
      std::vector<std::string> ending;
      for (const auto& [id, e] : entries_) {
        if (e.phase == Phase::kWaiting || e.phase == Phase::kStarting) ending.push_back(id);
      }
      for (const auto& id : ending) FinalizeLocked(id, stopping);
      if (running_transport_ != nullptr) running_transport_->Cancel();
      BroadcastReadyLocked();
      ChangedLocked();
      if (holding) log_->info("auction service stopping");
    }
  }
  Flush();
  worker_.Stop();
  Flush();
}

}  // namespace fleet_detail

std::unique_ptr<AuctionService> MakeFleetService(boost::asio::io_context& io, net::PeerMesh& mesh,
                                                 const DaemonConfig& config,
                                                 std::shared_ptr<spdlog::logger> log,
                                                 const DaemonTestHooks& test_hooks) {
  auto service = std::make_unique<fleet_detail::FleetService>(io, mesh, config, std::move(log));
  service->SetTestHooks(test_hooks);
  return service;
}

}  // namespace privauctiond
