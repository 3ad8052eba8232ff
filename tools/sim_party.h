// privauction-sim party: ONE party of a TLS fleet in its own process, so that tests can run a
// fleet as N processes on loopback and kill one of them for real.
//
// The fleet's certificates come from a directory (ca.pem, <id>.pem, <id>.key, as written by
// `privauction-sim pki`); ports are given on the command line. Every process is given the whole
// input file but uses only its own row: this is a test harness, not the daemon.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "privauctiond/net/peer_mesh.h"
#include "sim_auction.h"

namespace privauction::sim {

struct PartyRunOptions {
  AuctionRunOptions auction;  // values, helpers, params, seed (= session id)
  std::string fleet_dir;
  std::string id;
  uint16_t listen_port = 0;
  std::vector<privauctiond::net::PeerAddress> peers;  // every other party, with its port
  int connect_timeout_ms = 20000;
  // Failure detection as in the daemon (doc/threat-model.md, "Failures"): a link silent for
  // dead_after is down; a live peer stuck at one step for progress is cut off; the receive
  // timeout is only the outer ceiling on one wait.
  int receive_timeout_ms = 3600000;
  int dead_after_ms = 10000;
  int heartbeat_ms = 1000;
  int progress_ms = 300000;
  // Test hook: from this engine step on, this party hangs with its links up (sends nothing,
  // keeps heartbeating) until the others abort. 0: off.
  uint64_t test_stall_at_step = 0;
};

// Runs this party: mesh up, session set-up, the auction. The JSON always has "id", "party" and
// "status" ("ok" or the status code name); "task" when ok; "abort" {step, culprit, cause} when
// the auction ended with an agreed abort; "message" on errors. Errors only for bad options.
Result<nlohmann::json> RunParty(const PartyRunOptions& o);

// Writes a throwaway fleet PKI (ca.pem, <id>.pem, <id>.key) for `ids` into `dir`.
Status WriteTestFleet(const std::string& dir, const std::vector<std::string>& ids);

}  // namespace privauction::sim
