// Internals of the fleet's AuctionService (fleet_service.h): the FleetService class, shared by
// fleet_service.cc (construction, the API, shutdown), fleet_service_start.cc (the coordinator,
// starts, missed) and fleet_service_lifecycle.cc (the mesh side: readiness and declines;
// results and retries; the tick and what the worker runs). The worker thread and its queue are
// AuctionWorker (auction_worker.h). Not installed.
//
// Locking: one mutex guards all state. Mesh callbacks (io threads), API calls (any thread), the
// tick timer (io) and the worker take it briefly; nothing blocks under it (mesh sends only
// queue). Callbacks to the outside (OnFinal, the change callback) are collected under the lock
// and run after it is released (Flush). Methods named ...Locked need mu_ held.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <openssl/rand.h>
#include <spdlog/logger.h>

#include "privauction/random.h"
#include "privauctiond/auction_run.h"
#include "privauctiond/auction_service.h"
#include "privauctiond/auction_worker.h"
#include "privauctiond/control_message.h"
#include "privauctiond/fleet_service.h"
#include "privauctiond/net/peer_mesh.h"
#include "privauctiond/net/tls_transport.h"
#include "privauctiond/party_order.h"
#include "privauctiond/readiness.h"
#include "privauctiond/service_records.h"
#include "privauctiond/start_plan.h"
#include "privauctiond/start_rules.h"

namespace privauctiond::fleet_detail {

namespace asio = boost::asio;
using Clock = std::chrono::steady_clock;
using privauction::Bytes;

inline constexpr auto kTick = std::chrono::milliseconds(100);
inline constexpr auto kWaitLogAfter = std::chrono::seconds(10);
inline constexpr auto kWaitLogEvery = std::chrono::seconds(30);
inline constexpr size_t kMaxWaiting = 64;  // waiting submissions of one robot (busy beyond)
inline constexpr size_t kMaxRememberedIds = 100000;
inline constexpr size_t kMaxDeclines = 64;
inline constexpr size_t kMaxStartRecords = 1024;  // starts remembered (missed robots, retries)

inline std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? "none" : out;
}

inline void WipeRow(std::vector<int64_t>& row) {
  if (!row.empty()) privauction::SecureWipe(row.data(), row.size() * sizeof(int64_t));
  row.clear();
  row.shrink_to_fit();
}

inline std::vector<PeerRole> RolesOf(const net::PeerMesh& mesh, const DaemonConfig& config) {
  std::vector<PeerRole> roles;
  for (const auto& id : mesh.fleet()) {
    PeerRole role = PeerRole::kRobot;
    if (id == config.self_id) role = config.role;
    for (const auto& p : config.peers) {
      if (p.id == id) role = p.role;
    }
    roles.push_back(role);
  }
  return roles;
}

inline ApiError Error(ApiErrorCode code, std::string message) { return ApiError{code, std::move(message)}; }

inline uint64_t NewSessionId() {
  uint64_t id = 0;
  for (int i = 0; i < 8 && id == 0; ++i) {
    if (RAND_bytes(reinterpret_cast<unsigned char*>(&id), sizeof(id)) != 1) id = 0;
  }
  return id;
}

class FleetService final : public AuctionService, public net::MeshListener {
 public:
  FleetService(asio::io_context& io, net::PeerMesh& mesh, const DaemonConfig& config,
               std::shared_ptr<spdlog::logger> log);
  ~FleetService() override;
  // MakeFleetService's test hooks (the test-only daemon binary); before the first auction.
  void SetTestHooks(const DaemonTestHooks& hooks) { test_hooks_ = hooks; }

  std::optional<ApiError> Submit(SubmitRequest request) override;
  std::optional<ApiError> Withdraw(const std::string& auction) override;
  std::variant<AuctionResult, ApiError> Result(const std::string& auction) const override;
  uint64_t OnFinal(const std::string& auction,
                   std::function<void(const AuctionResult&)> done) override;
  void CancelOnFinal(uint64_t handle) override;
  uint64_t Watch(std::function<void(const AuctionEvent&)> on_event) override;
  void CancelWatch(uint64_t handle) override;
  ServiceStatus Status() const override;
  void SetChangeCallback(std::function<void()> changed) override;
  void UpdateTimeouts(const TimeoutConfig& timeouts) override;
  void Shutdown() override;

  void OnMeshFrame(int peer, net::LinkFrame frame) override;
  void OnLinkState(int peer, bool up) override;

 private:
  // A final auction leaves entries_ for results_ (and used_ids_).
  enum class Phase { kWaiting, kStarting, kRunning };
  struct Entry {  // robot: its submission; helper: an auction it was told to start
    int tasks = 0;
    int value_bits = 0;  // the auction's range (public)
    std::vector<std::string> names;
    std::string hash;
    std::vector<int64_t> row;  // robot, until the auction ends
    Phase phase = Phase::kWaiting;
    Clock::time_point deadline;  // robot: submit timeout
    uint64_t session = 0;
    int attempt = 0;                   // failed runs before this one (ReadyEntry::attempt)
    uint64_t participants = 0;         // starting or running: whom it runs among
    std::vector<std::string> retries;  // what ended each earlier attempt
    // A later attempt started without this robot while its own run was still on: the run's
    // failure is final as kMissed (the text is the reason).
    std::string missed;
  };
  // The last start this daemon heard of for an id (any daemon's; public): told again to a
  // robot it left out that still announces the id (it was away when the start went out).
  using StartRecord = StartMessage;
  // ---- under mu_ ----
  void ChangedLocked() { change_pending_ = true; }
  // Calls to run once the lock is released (Flush).
  void DeferLocked(std::vector<std::function<void()>> calls) {
    for (auto& call : calls) deferred_.push_back(std::move(call));
  }
  // Ends the live auction `id`: its row wiped, the entry gone, the result kept in results_
  // and its waiters called (after the lock).
  void FinalizeLocked(const std::string& id, AuctionResult r);
  void ResolveWaitersLocked(const std::string& id, const AuctionResult& r);
  // Tells every watcher of `e` (after the lock; Flush keeps the order).
  void EmitLocked(const AuctionEvent& e);
  void SendControlLocked(int peer, const ControlMessage& m);
  void BroadcastControlLocked(const ControlMessage& m);
  ReadyMessage ReadySetLocked() const;
  ReadySet OwnSetLocked() const;
  void BroadcastReadyLocked() { BroadcastControlLocked(ReadySetLocked()); }
  // What `id` waits with (task list, value range): readiness_.Reference with our own set.
  std::optional<ReadyEntry> ReferenceLocked(const std::string& id) const {
    return readiness_.Reference(id, OwnSetLocked());
  }
  std::vector<std::string> NotReadyLocked(const ReadyEntry& want) const {
    return readiness_.NotReady(want, OwnSetLocked());
  }
  std::set<std::string> KnownWaitingIdsLocked() const;
  void MaybeStartLocked();
  // This daemon starts auctions: it computes (a member, in committee mode) and no computing
  // peer with a smaller id is linked.
  bool CoordinatorLocked() const;
  bool Live(int peer) const { return peer == self_ || transport_.LinkUp(peer); }
  bool Computes(int peer) const { return order_.member(order_.to_core[peer]); }
  // `own`: OwnSetLocked(), made once by the caller for every id.
  StartFacts FactsLocked(const std::string& id, const ReadyEntry& ref, const ReadySet& own,
                         Clock::time_point now);
  void RecordStartLocked(const StartMessage& st);
  // A start that leaves this robot out: a waiting submission ends as missed.
  void LeftOutLocked(const StartMessage& st);
  std::string MissedReason(const std::string& id, const StartRecord& rec) const;
  // After a failed run: back to waiting at the next attempt (true), or false if it is final
  // (then `final_note` may say why a lost peer did not lead to a retry).
  bool RetryLocked(AuctionJob& job, const AuctionRunReport& rep, std::string* final_note);
  // Why the linked peers cannot run an auction now (below a quorum, fewer than 3 computing),
  // or "".
  std::string BelowQuorumLocked() const;
  // The party order of one auction: its participants only.
  PartyOrder OrderOf(const AuctionJob& job) const;
  void HandleStartLocked(int from, const StartMessage& st);
  void HandleDeclineLocked(int from, const DeclineMessage& d);
  void HandleReadyLocked(int from, const ReadyMessage& r);
  void RestoreLocked(AuctionJob& job);
  void CompleteLocked(AuctionJob& job, const AuctionRunReport& rep);
  void ExpireLocked(Clock::time_point now);

  // ---- no lock held ----
  void Flush();
  void ArmTick();
  void Tick();
  // Logs a wait of the running auction that has lasted kWaitLogAfter, then every kWaitLogEvery.
  void LogLongWait();
  std::optional<PeerWait> CurrentWait() const;
  // One started auction, on the worker thread: set-up, the MPC core, then CompleteLocked.
  void RunJob(AuctionJob& job);
  std::string LinkError(const PartyOrder& order, int core) const;
  // Once the session is set up: the auction's shape and the cost model's exact figures of one
  // iteration (progress_), and with fixed iterations the totals.
  void LogSetUp(const AuctionJob& job) const;

  asio::io_context& io_;
  net::PeerMesh& mesh_;
  const DaemonConfig config_;
  DaemonTestHooks test_hooks_;
  std::shared_ptr<spdlog::logger> log_;
  const std::vector<PeerRole> mesh_roles_;
  const PartyOrder order_;
  const int self_;  // mesh index
  const bool client_;  // committee mode, and this daemon is not a member
  const bool robot_;
  net::TlsTransport transport_;
  ProposalStash stash_;
  asio::steady_timer tick_;

  mutable std::mutex mu_;
  TimeoutConfig timeouts_;
  std::map<std::string, Entry> entries_;
  ReadinessTable readiness_;
  const int registered_robots_;
  const int quorum_;
  const int committee_quorum_;  // committee mode: members needed
  // Coordinator: when each waiting id (at its attempt) was first seen, for the gathering window.
  std::map<std::string, std::pair<int, Clock::time_point>> gather_;
  std::map<std::string, StartRecord> started_;
  std::deque<std::string> started_order_;  // oldest first, for the bound
  std::optional<std::string> running_;
  uint64_t running_session_ = 0;
  OrderedTransport* running_transport_ = nullptr;
  RunProgress progress_;                // the running auction's (RunFleetAuction writes it)
  Clock::time_point running_since_{};  // when the running auction's attempt began here
  DeclineLog declines_{kMaxDeclines};
  UsedIds used_ids_{kMaxRememberedIds};
  // This daemon's latest declines, sent again to a peer whose link comes up: a decline sent
  // while that link was down is lost, and the peer would wait out its whole set-up timeout
  // in a session that cannot start (and then end the auction as aborted).
  std::deque<DeclineMessage> own_declines_;
  static constexpr size_t kMaxOwnDeclines = 16;
  ResultStore results_;
  std::map<uint64_t, std::function<void(const AuctionEvent&)>> watchers_;
  uint64_t next_watch_ = 1;
  // Held while deferred calls run, so that two threads' Flush never interleave: the calls (and
  // so watch events) run in the order they were deferred under mu_.
  std::recursive_mutex flush_mu_;  // recursive: a deferred call may itself flush
  std::function<void()> changed_;
  // The last wait logged (step, peer) and when (io thread only).
  std::pair<uint64_t, std::string> wait_logged_;
  Clock::time_point wait_logged_at_{};
  bool change_pending_ = false;
  std::vector<std::function<void()>> deferred_;
  std::optional<LastAuction> last_;
  bool shutting_down_ = false;
  // Last: started first in the constructor, stopped first (it calls RunJob).
  AuctionWorker worker_;
};


}  // namespace privauctiond::fleet_detail
