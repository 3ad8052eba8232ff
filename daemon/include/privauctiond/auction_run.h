// One auction of a fleet, as the service's worker thread runs it: session set-up over the
// mesh (net::AgreeOnSession with a proposal covering the ordered party list with roles, every
// [auction] parameter, the auction's value range as `ell` and the task-list hash), then the
// MPC core (Shamir over N parties with t = floor((N-1)/2), an Engine with the [timeouts] and
// the [auction] prf, randomness from the system CSPRNG, RunAuction with this robot's row,
// Engine::Finish).
//
// Secrets: the row is only read; the caller wipes it. Nothing secret is logged or put in the
// report's reason (which names a peer and what happened, never a value).
//
// Threading: blocks the calling thread for the whole auction; never call it on an io thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "privauction/auction.h"
#include "privauction/status.h"
#include "privauctiond/config.h"
#include "privauctiond/net/session_setup.h"
#include "privauctiond/party_order.h"

namespace privauctiond {

struct AuctionJob {
  std::string auction;
  uint64_t session = 0;
  int tasks = 0;
  int value_bits = 0;  // the auction's range (the core's ell); kDerivedValueBits: derived
  std::string task_hash;
  std::vector<int64_t> row;  // robot: its own row; helper: empty
  int attempt = 0;
  uint64_t participants = 0;  // mesh indices (StartMessage::participants)
};

// The core's parameters for `job`: AuctionParamsFor(config) with ell = the job's value_bits.
privauction::AuctionParams JobParams(const AuctionConfig& config, const AuctionJob& job);

struct AuctionRunReport {
  privauction::Status status;  // ok, or why the auction did not finish
  bool setup_failed = false;    // the engine never started (set-up refused or timed out)
  std::optional<int> task;      // ok and a robot: its task (nullopt: unassigned)
  int iterations = 0;
  int value_bits = 0;  // the range it ran at (derived or given); 0: not known (a client)
  uint64_t rounds = 0;
  uint64_t bytes_sent = 0;
  uint64_t prf_bytes = 0;  // keystream of the PRFs (EngineStats::prf_bytes)
  uint64_t prg_bytes = 0;  // drawn from this daemon's DRBG (EngineStats::prg_bytes)
  double duration_ms = 0;
  std::string variants;         // what ran, as in the session proposal ("relay=...,...")
  std::string reason;           // !ok: public, names the peer and what happened
  int culprit_core = -1;        // !ok and an agreed abort: the blamed party (core index)
  // !ok, and this daemon reported the culprit lost itself: its own link's last error to the
  // culprit (for its journal; not in `reason`, which every party shares).
  std::string culprit_link_error;
  // !ok: no output can exist anywhere (this party had not begun sending output shares, or, a
  // committee client, had none) and a peer was lost or stuck, so the auction may run again
  // (doc/threat-model.md, "Retries"). A helper may always run again after a lost or stuck peer.
  bool retryable = false;
};


// Whether the engine of this fleet's computing peers (all of them, or the committee) uses PRSS
// for its randomness: up to 12 computing peers; past that, interactive randomness.
bool FleetUsesPrss(const PartyOrder& order);

// The relay and protocol variants of `job` (bertsekas): those fixed in the config, the rest
// chosen by the cost model from the public shape and the configured link. The paper's
// algorithm runs with the defaults. InvalidArgument when the config asks for what this fleet
// cannot run (direct squares without PRSS).
privauction::Result<privauction::VariantChoice> FleetVariants(const PartyOrder& order,
                                                              const AuctionConfig& config,
                                                              const AuctionJob& job);

// The set-up proposal every party of `job` must agree on (with the variants it will run).
net::SessionProposal FleetProposal(const PartyOrder& order, const AuctionConfig& config,
                                   const AuctionJob& job,
                                   const privauction::VariantChoice& variants);

// How far a running auction has got: written by RunFleetAuction on the worker thread, read by
// status on any thread. The per-iteration figures are the cost model's exact ones for the
// variants chosen (cost_model.h, EstimateIteration), this party's share of the bytes; 0 until
// known, and 0 for the paper's algorithm and for a committee client, which do not iterate here.
struct RunProgress {
  std::atomic<bool> in_setup{false};
  std::atomic<int> iterations{0};  // begun so far (AuctionParams::progress_iterations)
  std::atomic<uint64_t> rounds_per_iteration{0};
  std::atomic<uint64_t> bytes_per_iteration{0};

  void Reset() {
    in_setup = true;
    iterations = 0;
    rounds_per_iteration = 0;
    bytes_per_iteration = 0;
  }
};

// Runs `job` over `transport` (the ordered transport of job.session). `link_error(core index)`
// gives the mesh's last link error of that peer, for the journal of an abort this daemon
// reported. `progress` is reset, then shows set-up (in_setup until set-up has succeeded) and
// the iterations. `set_up`, if given, is called (on this thread) once the session
// is set up (proposals agreed, PRSS keys agreed) and the auction proper begins.
AuctionRunReport RunFleetAuction(OrderedTransport& transport, const PartyOrder& order,
                                 const AuctionConfig& config, const TimeoutConfig& timeouts,
                                 const AuctionJob& job, RunProgress& progress,
                                 const std::function<std::string(int)>& link_error,
                                 const std::function<void()>& set_up = {},
                                 const privauction::TestCheat& test_cheat = {});

// The public reason of a failed auction: for an agreed abort, the same text on every party that
// agreed on it (`aborted at step N: ID reports ID2 lost (link down or peer stopped)`; the
// reporter is named, whom it blames is its claim), from the abort and the order alone; else the
// status's message. Indices outside the order are not named.
std::string FleetAbortReason(const privauction::Status& s, const PartyOrder& order);

}  // namespace privauctiond
