// Session set-up: before an auction, every party proves it is about to run the same one.
//
// Each party sends its proposal to every other party (one round, as kSetup frames over the
// mesh, at session 0 and step kSetupStep) and compares each received proposal with its own,
// field by field, in a fixed order: version, session id, the ordered party list, each public
// parameter (p, ell, kappa, epsilon schedule, match test, k, caps, ...) and the hash of the
// public task list. The first field that differs ends the set-up with FailedPrecondition naming
// the party and the field. Everything in a proposal is public; nothing secret is sent.
//
// The PRSS keys are agreed afterwards by Engine::Setup, over the same links.
//
// Test hooks of the core (AuctionParams::TestHooks, ClusterOptions::TestHooks) never run in a
// session: build a proposal only from parameters that pass RefuseTestHooks, and parameter names
// beginning with "test" are reserved: a proposal carrying one, ours or a peer's, is refused.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "privauction/auction.h"
#include "privauction/status.h"
#include "privauction/transport.h"

namespace privauctiond::net {

struct SessionProposal {
  uint64_t session_id = 0;
  std::vector<std::string> parties;  // peer ids in party-index order (sorted)
  std::vector<std::pair<std::string, std::string>> params;  // name, canonical public value
  std::string task_hash;  // hex SHA-256 of the public task list
};

// Canonical text encoding: "privauction-setup 1\n" then one "name=value\n" line per field.
privauction::Bytes EncodeProposal(const SessionProposal& p);
// DataLoss on anything malformed (no echo of the bytes).
privauction::Result<SessionProposal> DecodeProposal(const privauction::Bytes& bytes);

// The name of the first field where `theirs` differs from `ours` (empty when they agree), and
// both values (public) for the error message.
struct FieldDifference {
  std::string field;
  std::string ours;
  std::string theirs;
};
FieldDifference FirstDifference(const SessionProposal& ours, const SessionProposal& theirs);

// Hex SHA-256 of a public task list (its canonical text form, e.g. the JSON array of tasks).
std::string TaskListHash(const std::string& canonical_task_list);

// InvalidArgument naming the hook when `params` has any test hook set (HasTestHooks): such
// parameters must never reach a session between daemons.
privauction::Status RefuseTestHooks(const privauction::AuctionParams& params);

// Runs the set-up exchange over `transport`: sends `mine` to all (to every reachable party even
// when some send fails; then Unavailable naming the first unreachable one), waits until `deadline` for
// every other party's proposal and checks them. Also checks that mine.parties has one entry per
// party of the transport and that `mine` carries no reserved "test..." parameter
// (InvalidArgument, nothing sent). Errors: FailedPrecondition naming party and field, or a
// peer's reserved parameter; DeadlineExceeded or Unavailable naming the party that did not
// answer. `with`, if not empty, limits the exchange to those parties (committee mode: a client
// exchanges with the members, which exchange with everyone, so all still agree).
// `culprit`, if given, is set to the party whose proposal was missing, malformed or different
// (-1 when the error is this party's own or there is none).
privauction::Status AgreeOnSession(privauction::Transport& transport, const SessionProposal& mine,
                                   privauction::Clock::time_point deadline,
                                   const std::vector<int>& with = {}, int* culprit = nullptr);

}  // namespace privauctiond::net
