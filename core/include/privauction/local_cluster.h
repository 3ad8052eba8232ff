// LocalCluster: N parties in one process, one thread each, over an InMemoryNetwork, for tests,
// benchmarks and privauction-sim. Each party gets its own Prg (seeded from the run's seed and
// its index, or from the system CSPRNG), its own Engine, and runs the same body.
//
// Not for production: every party lives in one address space.
#pragma once

#include <chrono>
#include <functional>
#include <vector>

#include "privauction/engine.h"
#include "privauction/faulty_transport.h"
#include "privauction/field.h"
#include "privauction/status.h"

namespace privauction {

struct ClusterOptions {
  int parties = 3;         // endpoints: the engine's parties, and in committee mode the clients
  int threshold = -1;      // -1: floor((C - 1) / 2), C the engine's parties
  // Committee mode (committee.h): the endpoints that run the engine, ascending; the others run
  // the client body. Empty: every endpoint is a party.
  std::vector<int> committee;
  std::chrono::milliseconds client_output_timeout{3600000};
  uint64_t seed = 1;       // per-party Prg = Prg::FromSeed(seed, party, engine.prf)
  bool system_randomness = false;  // seed the parties' Prgs from RAND_bytes instead
  EngineOptions engine;
  std::vector<FaultPlan> faults;  // per party; empty: no faults
  // Test hooks (LevelDB style): tests only, refused where a session set-up runs (RunParties
  // with `before_setup`).
  struct TestHooks {
    bool allow_t0 = false;  // t = 0: every party sees every secret
    // Party cheat_party (-1: none) runs with `cheat` (engine.h, TestCheat); every other party
    // runs without one, whatever options.engine.test_cheat says.
    int cheat_party = -1;
    TestCheat cheat;
  };
  TestHooks test_hooks;
};

// What a party's body may record about itself.
class PartyContext {
 public:
  explicit PartyContext(Engine& e) : engine_(e) {}
  // Mark the start and end of the measured operation (stats and wall time between the marks).
  void BeginOp();
  void EndOp();
  Engine& engine() { return engine_; }

  EngineStats op_stats;
  double op_ms = 0;

 private:
  Engine& engine_;
  EngineStats start_;
  std::chrono::steady_clock::time_point t0_;
};

struct PartyOutcome {
  Status status;             // of the body (or of Setup / Finish)
  EngineStats op_stats;      // between BeginOp and EndOp
  EngineStats total_stats;   // the whole session
  double op_ms = 0;
  double total_ms = 0;
  std::vector<RevealRecord> reveals;
  std::vector<PhaseCost> phases;  // Engine::PhaseCosts (members only)
  bool uses_prss = false;
  bool client = false;  // committee mode: this endpoint ran the client body
};

using PartyBody = std::function<Status(PartyContext&)>;
class CommitteeClient;
using ClientBody = std::function<Status(CommitteeClient&)>;

// Runs Setup, the body and Finish on every party; returns one outcome per party. Errors only for
// bad options (e.g. t = 0 without test_hooks.allow_t0); protocol failures are in the outcomes.
// In committee mode `client_body` runs on every endpoint outside options.committee.
Result<std::vector<PartyOutcome>> RunLocalCluster(const Field& field, const ClusterOptions& options,
                                                  const PartyBody& body,
                                                  const ClientBody& client_body = nullptr);

// The same over transports the caller made (one per party, e.g. the TLS endpoints of a loopback
// fleet); options.parties must equal transports.size() and transports[i]->self() must be i.
// `before_setup`, if set, runs on each party's (and client's) thread first (e.g. the session set-up exchange);
// an error there is that party's outcome. A session set-up is for real sessions: with
// `before_setup`, options.test_hooks must be unset (InvalidArgument otherwise).
using PartyHook = std::function<Status(int party, Transport& transport)>;
Result<std::vector<PartyOutcome>> RunParties(const Field& field, const ClusterOptions& options,
                                             const std::vector<Transport*>& transports,
                                             const PartyBody& body,
                                             const PartyHook& before_setup = nullptr,
                                             const ClientBody& client_body = nullptr);

}  // namespace privauction
