// Committee mode (doc/protocols.md, "Committee mode"): C compute parties (the committee) run the
// engine among themselves; every other endpoint of the transport is a client that deals its
// private inputs to the committee and receives its private outputs from it, and talks to nothing
// else. A client's traffic is one frame to each member (its shares, degree t over the C members)
// and one frame from each member (that member's shares of the client's outputs).
//
// Privacy against any t members together with any number of clients: what a member receives
// from a client is t-wise uniform, and what a client receives is the sharing of its own output
// only (doc/threat-model.md, "Committee mode").
//
// Steps: client frames use two reserved steps above every engine step (kClientInputStep,
// kClientOutputStep in wire.h), so a client never needs to know how many rounds the committee
// has run.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "privauction/engine.h"
#include "privauction/field.h"
#include "privauction/random.h"
#include "privauction/shamir.h"
#include "privauction/status.h"
#include "privauction/transport.h"
#include "privauction/wire.h"

namespace privauction {

// A committee for a transport of `endpoints` endpoints: at least 3 members (t >= 1), distinct,
// ascending, in range. InvalidArgument naming the problem.
Status CheckCommittee(const std::vector<int>& committee, int endpoints);

struct ClientOptions {
  uint64_t session = 1;
  // How long a client waits for its outputs: the whole computation of the committee. On the TLS
  // mesh a lost or stuck member ends the wait sooner (tls_transport.h); this is the ceiling.
  std::chrono::milliseconds output_timeout{3600000};
  std::chrono::milliseconds abort_grace{200};
  // Malicious mode (engine.h, Security): the members verify the client's shares, and an
  // inconsistent output sharing is an integrity failure (a member deviated), not DataLoss.
  Security security = Security::kSemiHonest;
  // Test hook (engine.h, TestCheat), never set by a daemon: phase kInput deals one member
  // (victim, a member's index; else the first) a share off the polynomial.
  TestCheat test_cheat;
};

// One client's side of a committee session. Thread affinity as Engine.
class CommitteeClient {
 public:
  // `shamir` is the committee's (C members, threshold t); `committee` the members' transport
  // indices, ascending. The transport's own endpoint must not be one of them.
  CommitteeClient(const Shamir& shamir, Transport& transport, Prg& rng,
                  std::vector<int> committee, ClientOptions options);

  int self() const { return transport_.self(); }
  const std::vector<int>& committee() const { return committee_; }
  const Field& field() const { return shamir_.field(); }

  // Deals each value as a fresh degree-t sharing (randomness from the client's Prg) and sends
  // member k its shares, one frame at kClientInputStep. Errors: InvalidArgument for a bad
  // committee; Aborted (the agreed abort) when a link is down.
  Status SendInputs(const std::vector<Fp>& values);
  // Waits for every member's frame at kClientOutputStep: `secret_count` shares, then
  // `public_count` public values that every member must send alike. Returns the reconstructed
  // secrets (checked against all C shares: any inconsistency is DataLoss), then the public
  // values. Aborted with the agreed abort when the committee aborts or a member is lost.
  Result<std::vector<Fp>> ReceiveOutputs(size_t secret_count, size_t public_count);
  // Ends the session with an abort blamed on this client (e.g. its own input is invalid).
  Status Abort(const Status& reason);

  const EngineStats& stats() const { return stats_; }
  const std::optional<Status>& aborted() const { return aborted_; }

 private:
  // `where` names this client's own integrity failure (its check of its output shares).
  Status Fail(const Status& local, int culprit, uint64_t step, std::string_view where = {});
  Result<std::vector<Fp>> Combine(const std::vector<std::vector<Fp>>& in, size_t secret_count,
                                  size_t public_count);

  const Shamir& shamir_;
  Transport& transport_;
  Prg& rng_;
  std::vector<int> committee_;
  ClientOptions options_;
  EngineStats stats_;
  std::optional<Status> aborted_;
};

}  // namespace privauction
