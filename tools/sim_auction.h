// privauction-sim auction: one secure auction among n robots and h helpers over the in-memory
// transport, with the JSON report of the contract.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "privauction/auction.h"
#include "privauction/engine.h"
#include "privauction/link_model.h"
#include "privauctiond/net/session_setup.h"

namespace privauction::sim {

struct AuctionRunOptions {
  std::vector<std::vector<int64_t>> values;  // one row per robot
  int helpers = 0;
  uint64_t seed = 1;
  std::optional<int> ell;  // default: the smallest bit length that fits the values
  // --ell derived: the parties compute the range on shares (DeriveValueBits) below this
  // ceiling, as a daemon does for a submit without value_bits; `ell` is then unused.
  bool derive_ell = false;
  int ell_ceiling = 16;
  AuctionParams params;    // params.ell is overwritten by `ell`
  std::optional<int64_t> epsilon_start;  // bertsekas: first epsilon (scaled units)
  int64_t theta = 0;                     // bertsekas: schedule divisor (0: the default)
  RandomnessMode randomness = RandomnessMode::kAuto;
  PrfKind prf = PrfKind::kAes128;  // the cipher of every party's PRFs and Prg (random.h)
  bool check_reference = true;  // compare with the plaintext reference, report "reference_match"
  // "memory": the in-memory transport; "tls": one TLS endpoint per party on 127.0.0.1, with
  // throwaway certificates, session set-up first, and link figures in the report.
  std::string transport = "memory";
  double delay_ms = 0;   // tls: one-way delay added to every link by a relay
  double jitter_ms = 0;  // tls: extra uniform delay per chunk (order kept)
  LinkModel link;        // for the report's modelled_s (link_model.h) and ChooseVariants
  // Protocol variants (cost_model.h): "auto" lets ChooseVariants pick on `link`.
  std::string relay = "auto";    // auto, all-to-all, king
  std::string argmax = "auto";   // auto, all-pairs, tournament
  std::string squares = "auto";  // auto, reduced, direct
  // Malicious security (engine.h, Security): the in-memory transport only in this revision.
  Security security = Security::kSemiHonest;
  // Test hook: party test_cheat_party (-1: none) cheats as test_cheat says (engine.h,
  // TestCheat); the report then says what the honest parties got ("test_cheat").
  int test_cheat_party = -1;
  TestCheat test_cheat;
  // Committee mode (committee.h): the party indices (robots 0..n-1, then helpers) that compute,
  // ascending; the robots outside are clients. Empty: every party computes. Over TLS a client
  // links to the members only, as in the daemon.
  std::vector<int> committee;
  // Check and choose only: the JSON has the shape, "variants" (with the exact per-iteration
  // cost of the chosen variants) and "plan_only": true; no party runs.
  bool plan_only = false;
};

// Parses {"values": [[...], ...]}: InvalidArgument with a one-line message on anything else.
Result<std::vector<std::vector<int64_t>>> ParseAuctionInput(const std::string& text);

// The epsilon list used for bertsekas under these options (public).
std::vector<int64_t> BertsekasSchedule(const AuctionRunOptions& o, int n, int m, int ell);

Result<nlohmann::json> RunAuctionSim(const AuctionRunOptions& o);

// The relay and variants for `o`: ChooseVariants on o.link, then o's explicit choices. `prss`
// is whether the engines will use PRSS. Fills *report with the choice and the estimate.
Status ResolveVariants(const AuctionRunOptions& o, int parties, bool prss, AuctionParams* params,
                       EngineOptions* engine, nlohmann::json* report);

// The auction parameters for `o` (ell, epsilon schedule), after checking the input.
Result<AuctionParams> PrepareParams(const AuctionRunOptions& o);

// What every party checks at session set-up: the public parameters, the ordered ids, the
// number of tasks (the simulator's tasks are anonymous). InvalidArgument when `params` has a
// test hook set (privauctiond::net::RefuseTestHooks).
Result<privauctiond::net::SessionProposal> ProposalFor(const AuctionRunOptions& o,
                                                       const AuctionParams& params,
                                                       const std::vector<std::string>& ids,
                                                       int n, int m, uint64_t session,
                                                       Relay relay);

}  // namespace privauction::sim
