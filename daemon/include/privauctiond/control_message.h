// Control messages between daemons of a fleet: what travels in kControl link frames (session =
// step = 0) for the auction lifecycle (doc/daemon.md, grammar in doc/wire-format.md "Control
// messages"). Everything here is public metadata: auction ids, task counts, value ranges,
// task-list hashes and session ids; never a value, a share or an assignment.
//
//   ready   = the sender's whole ready set (state, not a delta): every auction id it is waiting
//             to run, with its task count, value range (value_bits) and task-list hash. Sent on
//             every change and to a peer whose link comes up.
//   start   = from the coordinator (the least id among the live peers, or live members): run
//             `auction` now as `session`, attempt `attempt`, among `participants` only.
//   decline = the sender cannot run a start it received (withdrawn, timed out, another task
//             list or value range); the set-up of that session fails everywhere and the auction
//             waits again.
//
// Errors: DecodeControl returns DataLoss naming the field; it never echoes payload bytes.
// Thread-compatible (pure functions).
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "privauction/status.h"
#include "privauction/transport.h"

namespace privauctiond {

inline constexpr size_t kMaxReadyEntries = 1024;
inline constexpr size_t kTaskHashChars = 64;  // hex SHA-256
// The range of an auction's value_bits on the wire (the [auction] value_bits range of config.cc;
// a fleet's own value_bits is the ceiling of its auctions').
inline constexpr int kMinValueBits = 2;
inline constexpr int kMaxValueBits = 40;
// value_bits 0 on the wire and in a job: the auction runs at the range its values need, computed
// on shares (privauction::DeriveValueBits), below the fleet's value_bits as the ceiling.
inline constexpr int kDerivedValueBits = 0;

// "derived" or the number, for logs and messages.
std::string ValueBitsText(int value_bits);

struct ReadyEntry {
  std::string auction;
  int tasks = 0;
  int value_bits = 0;     // the auction's range: values in [-2^(b-1), 2^(b-1)); 0: derived
  std::string task_hash;  // kTaskHashChars lowercase hex
  // Runs of this auction that failed before any output, so far (doc/daemon.md, "Retries"):
  // 0 for a fresh submission. Not part of the auction's identity (Same in readiness.cc).
  int attempt = 0;
  friend bool operator==(const ReadyEntry&, const ReadyEntry&) = default;
};

// Retries of one auction id stop here: its next failure is final.
inline constexpr int kMaxAttempts = 8;


struct ReadyMessage {
  std::vector<ReadyEntry> entries;
};

struct StartMessage {
  std::string auction;
  uint64_t session = 0;
  int tasks = 0;
  int value_bits = 0;
  std::string task_hash;
  int attempt = 0;             // 0 .. kMaxAttempts - 1
  uint64_t participants = 0;   // bit i: mesh index i (the fleet's sorted ids) takes part
};

struct DeclineMessage {
  std::string auction;
  uint64_t session = 0;
};

using ControlMessage = std::variant<ReadyMessage, StartMessage, DeclineMessage>;

privauction::Bytes EncodeControl(const ControlMessage& message);
privauction::Result<ControlMessage> DecodeControl(const privauction::Bytes& payload);

// The auction-id rule of the API: 1 to 64 characters of [A-Za-z0-9._-].
bool IsValidFleetAuctionId(const std::string& id);

// The canonical text of a public task list ("tasks M\n", then "LEN:NAME\n" per name if named)
// and its hex SHA-256 (net::TaskListHash of that text).
std::string CanonicalTaskList(int tasks, const std::vector<std::string>& names);
std::string FleetTaskListHash(int tasks, const std::vector<std::string>& names);

}  // namespace privauctiond
