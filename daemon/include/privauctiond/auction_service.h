// AuctionService: the auction lifecycle of one daemon (doc/daemon.md). It keeps this robot's
// submissions, tells the other daemons over the mesh which auction ids it is ready for (public
// metadata only: id, task count, task-list hash), starts an auction when every registered robot
// is ready for the same id with the same task list, runs it with the MPC core on a worker
// thread, and keeps each finished auction's result (this robot's own task) in memory.
//
// Threading: every method may be called from any thread and never blocks on the network or on
// a running auction (the API's io thread calls it). Callbacks (OnFinal, the change callback)
// run on a service thread or an io thread; they must not block and must not call back into the
// service synchronously.
//
// Secrets: rows live in memory only and are wiped when their auction ends (finished, aborted,
// withdrawn, expired); nothing is written to disk; no row, share, price or other robot's task
// appears in a log line, an error or the status.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "privauctiond/api_types.h"

namespace privauctiond {

struct ClientCredentials {  // SO_PEERCRED of the API connection, for the log line of a submit
  int pid = -1;
  int uid = -1;
  int gid = -1;
};

struct SubmitRequest {
  std::string auction;
  std::vector<int64_t> values;
  std::vector<std::string> task_names;  // empty: unnamed tasks 0..m-1; else one per value
  // The auction's value range (public metadata, the same from every robot): values in
  // [-2^(b-1), 2^(b-1)). nullopt: the fleet's [auction] value_bits, which is also the ceiling.
  std::optional<int> value_bits;
  ClientCredentials client;
};

class AuctionService {
 public:
  virtual ~AuctionService() = default;

  // Accepts a robot's row (nullopt) or says why not. Checks: auction id, length (1..max_tasks,
  // names if given one per value), range (the auction's value_bits, 2..the fleet's), robot
  // role, not already submitted, not running or finished, same task list and value_bits as
  // other robots already announced.
  virtual std::optional<ApiError> Submit(SubmitRequest request) = 0;
  // Takes a submission back while its auction has not started (its row is wiped).
  virtual std::optional<ApiError> Withdraw(const std::string& auction) = 0;
  // This robot's result now; kUnknownAuction if this daemon holds nothing under that id.
  virtual std::variant<AuctionResult, ApiError> Result(const std::string& auction) const = 0;
  // Calls `done` once, when `auction` is no longer pending (at once if it already is not).
  // Returns a handle for CancelOnFinal; 0 if the auction is unknown (done is not called).
  virtual uint64_t OnFinal(const std::string& auction,
                           std::function<void(const AuctionResult&)> done) = 0;
  virtual void CancelOnFinal(uint64_t handle) = 0;
  // Calls `on_event` for every event of this daemon's auctions from now on (submitted, started,
  // retried, result), in the order they happened, until CancelWatch. Returns its handle (never
  // 0). The callback runs on a service or io thread, with no service lock held.
  virtual uint64_t Watch(std::function<void(const AuctionEvent&)> on_event) = 0;
  virtual void CancelWatch(uint64_t handle) = 0;
  virtual ServiceStatus Status() const = 0;
  // Called (not too often, from any thread) whenever links, queue or the running auction
  // change, e.g. to refresh systemd's STATUS=.
  virtual void SetChangeCallback(std::function<void()> changed) = 0;
  // Reload what can change safely (timeouts that apply to the next auction).
  virtual void UpdateTimeouts(const TimeoutConfig& timeouts) = 0;
  // Aborts a running auction (its clients read `aborted` with "daemon stopping"), fails every
  // pending submission the same way, and refuses new work. Returns once the worker is idle.
  virtual void Shutdown() = 0;
};

}  // namespace privauctiond
