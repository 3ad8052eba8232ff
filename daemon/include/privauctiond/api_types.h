// The values the local API (doc/api.md) exchanges with the auction service: error codes, a
// robot's own result, and the public status of this daemon. Nothing here is secret except a
// robot's own task, which only that robot's daemon holds and only its own clients may read.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "privauctiond/config.h"

namespace privauctiond {

// Error codes of API responses; ApiErrorName gives the wire name (doc/api.md).
enum class ApiErrorCode {
  kBadRequest,        // "bad_request": not JSON, not an object, a field missing or mistyped
  kTooLarge,          // "too_large": the request line exceeds max_request_bytes
  kUnknownOp,         // "unknown_op"
  kBadAuctionId,      // "bad_auction_id": not 1-64 characters of [A-Za-z0-9._-]
  kWrongLength,       // "wrong_length": values (or tasks) of a length the task list forbids
  kOutOfRange,        // "out_of_range": a value outside the auction's value_bits, or value_bits
                      // outside 2..the fleet's value_bits
  kTaskListMismatch,  // "task_list_mismatch": other robots announced another task list
  kValueBitsMismatch,  // "value_bits_mismatch": other robots announced another value_bits
                       // (the auction's value range)
  kAlreadySubmitted,  // "already_submitted"
  kAuctionRunning,    // "auction_running": it has started; nothing can change it now
  kAuctionFinished,   // "auction_finished": finished or aborted; ids are never reused
  kNotARobot,         // "not_a_robot": this daemon is a helper
  kUnknownAuction,    // "unknown_auction": this daemon holds nothing under that id
  kBusy,              // "busy": too many clients or pending submissions
  kShuttingDown,      // "shutting_down"
  kTimeout,           // "timeout": sent once, unprompted, before the server closes a connection
                      // whose request line stayed unfinished or that stayed idle
  kUnsupportedApi,    // "unsupported_api": the request names an API version this daemon does
                      // not speak (doc/api.md, "Versions")
  kAuctionMissed,     // "auction_missed": the auction started without this robot; submit
                      // again under a new id
};
const char* ApiErrorName(ApiErrorCode code);

struct ApiError {
  ApiErrorCode code;
  std::string message;  // for people; never contains a submitted value
};

// A robot's own result of one auction.
struct AuctionResult {
  // kMissed: the auction started (or was run again) among robots this one was not among.
  enum class State { kPending, kAssigned, kUnassigned, kAborted, kMissed };
  State state = State::kPending;
  std::optional<int> task;  // kAssigned: index into the task list
  std::string task_name;    // kAssigned and the task list had names
  std::string reason;       // kAborted, kMissed: what happened, naming the peer (public)
  // The peer ids the auction ran among (its last attempt): kAssigned, kUnassigned, kMissed.
  std::vector<std::string> participants;
  int attempts = 0;  // runs of the auction this daemon took part in (a retry is one more)
};
// pending|assigned|unassigned|aborted|missed
const char* AuctionStateName(AuctionResult::State state);

// One event of this robot's auctions, for `watch` (doc/api.md, "Watch"). Only what this robot
// may know: its own submissions, the public progress of its auctions, its own result.
struct AuctionEvent {
  enum class Kind { kSubmitted, kStarted, kRetried, kResult };
  Kind kind = Kind::kSubmitted;
  std::string auction;
  int tasks = 0;                          // submitted, started
  int attempt = 0;                        // started: this attempt; retried: the one that ended
  std::vector<std::string> participants;  // started
  std::string reason;                     // retried: what ended the attempt
  AuctionResult result;                   // result: the final result, as `result` answers
};
// submitted|started|retried|result
const char* AuctionEventName(AuctionEvent::Kind kind);

struct PeerStatus {
  std::string id;
  PeerRole role = PeerRole::kRobot;
  bool link_up = false;
  std::string last_error;  // why the last link ended (empty if never)
  bool linked = true;      // false: no link by design (committee mode, two clients)
  int committee = -1;      // committee mode: 1 a member, 0 a client; -1: no committee
};

// What a running auction is waiting for (public protocol positions only).
struct PeerWait {
  std::string peer;          // the peer id whose data this daemon waits for
  uint64_t step = 0;         // the step it waits at
  double waited_s = 0;       // how long, so far
  bool peer_alive = false;   // its link is up
  std::optional<uint64_t> peer_step;  // the step the peer last said it is at, if known
};
// "step 303: waiting for robot-04 for 12 s (alive, at step 301)"
std::string DescribeWait(const PeerWait& w);

// How far the running auction has got here (status; doc/api.md "status"). The per-iteration
// figures are the cost model's exact ones for the variants it runs (0: not known, e.g. the
// paper's algorithm or a committee client); the iteration count itself depends on the rows, so
// the total is known in advance only with fixed iterations.
struct RunningProgress {
  double elapsed_s = 0;  // since this attempt began here (set-up included)
  int iterations = 0;    // begun
  uint64_t step = 0;     // the engine's step of the last frame sent (one per round)
  uint64_t bytes_sent = 0;
  uint64_t rounds_per_iteration = 0;
  uint64_t bytes_per_iteration = 0;  // this party's
  int max_iterations = 0;            // the cap, or the fixed count
  bool fixed = false;                // fixed_iterations: max_iterations is the exact count
};

struct AuctionSummary {
  std::string id;
  int tasks = 0;
  std::vector<std::string> not_ready;  // peer ids (robots) that have not submitted
  std::optional<PeerWait> waiting_for;  // the running auction only, after a wait of 1 s
  std::string stage;  // the running auction only: "setup" (session set-up) or "auction"
  // The auction's range (public, chosen by the robots' software); 0 (kDerivedValueBits): derived
  // on shares when it runs.
  int value_bits = 0;
  // Waiting: registered robots whose link is down here (they cannot take part now), and the
  // robots ready for it (this one included) against the quorum.
  std::vector<std::string> absent;
  int ready = 0;
  // Running: the peers it runs among, the collusion threshold among them, and the attempt
  // (1 for the first run; one more per retry).
  std::vector<std::string> participants;
  int threshold = 0;
  int attempt = 0;
  // Earlier attempts of this auction and what ended each ("attempt 1: peer robot-03 lost ...").
  std::vector<std::string> retries;
  RunningProgress progress;  // the running auction only
};

struct LastAuction {
  std::string id;
  std::string state;  // finished | aborted
  int iterations = 0;
  uint64_t rounds = 0;
  uint64_t bytes_sent = 0;  // this daemon's
  double duration_ms = 0;
  std::string reason;  // aborted
  uint64_t prf_bytes = 0;  // this daemon's PRF keystream (EngineStats::prf_bytes)
  uint64_t prg_bytes = 0;  // drawn from its DRBG (EngineStats::prg_bytes)
  int value_bits = 0;      // the range it ran at (derived or given); 0: not known here
  std::vector<std::string> participants;  // the peers of its last attempt
  int threshold = 0;                      // t among them
  int attempts = 0;                       // runs, retries included
};

struct ServiceStatus {
  std::string self_id;
  PeerRole role = PeerRole::kRobot;
  std::string committee;          // committee mode: "member" or "client"; else empty
  std::vector<PeerStatus> peers;  // every other registered peer
  std::optional<AuctionSummary> running;
  std::vector<AuctionSummary> queued;   // every robot ready, in start order
  std::vector<AuctionSummary> waiting;  // some robot not ready yet
  std::optional<LastAuction> last;
  // Robots an auction needs (doc/daemon.md, "Participants"): committee mode counts members.
  int quorum = 0;
  int registered_robots = 0;
  int64_t gather_ms = 0;
  int committee_quorum = 0;   // committee mode: members needed, of committee_members
  int committee_members = 0;  // 0: no committee
};

}  // namespace privauctiond
