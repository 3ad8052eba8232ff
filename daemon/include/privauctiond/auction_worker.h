// The fleet service's worker: one thread that runs started auctions one at a time, in the
// order they were started (doc/daemon.md, "Auction lifecycle"). It holds the queue of started
// auctions that have not reached it yet; what running one means (the session set-up, the MPC
// core, the result) is the caller's `run`.
//
// Secrets: a queued job carries its robot's row. A job taken back (Take), dropped at Stop, or
// pushed after Stop has its row wiped unless it is handed back to the caller.
//
// Locking: its own mutex guards only the queue; `run` is called with no lock of the worker's
// held, so `run` may take the caller's lock, and the caller may call Push, Take and Queued
// under that lock (lock order: the caller's, then the worker's).
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "privauctiond/auction_run.h"

namespace privauctiond {

class AuctionWorker {
 public:
  using Run = std::function<void(AuctionJob& job)>;
  // Starts the thread. `run` is called on it for each job in turn; the job's row is wiped
  // after `run` returns.
  explicit AuctionWorker(Run run);
  ~AuctionWorker();  // Stop()
  AuctionWorker(const AuctionWorker&) = delete;
  AuctionWorker& operator=(const AuctionWorker&) = delete;

  // Queues `job` behind the others. After Stop, the job is wiped and dropped.
  void Push(AuctionJob job);
  // Takes back the queued jobs that `match` (none that `run` already has), in queue order.
  std::vector<AuctionJob> Take(const std::function<bool(const AuctionJob&)>& match);
  // Wipes and drops every queued job; returns how many.
  size_t Clear();
  // The queued jobs, without their rows (for status).
  std::vector<AuctionJob> Queued() const;
  size_t queued() const;
  // Drops the queue (Clear), lets the job in `run` finish (the caller cancels it if it must
  // end early), and joins the thread. Never call it from `run` or under a lock `run` takes.
  void Stop();

 private:
  void Loop();

  const Run run_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<AuctionJob> jobs_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace privauctiond
