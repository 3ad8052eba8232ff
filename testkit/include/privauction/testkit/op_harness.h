// The "input, run, open" harness of the protocol tests: N parties in one process over the
// in-memory transport; party 0 inputs a vector, every party runs the operation under test on
// the shares, and the result is opened (a logged reveal labelled "test-result"). For tests only.
#pragma once

#include <chrono>
#include <functional>
#include <vector>

#include <gtest/gtest.h>

#include "privauction/local_cluster.h"

namespace privauction::testkit {

struct OpRun {
  std::vector<std::vector<Fp>> opened;  // per party ("test-result")
  std::vector<PartyOutcome> parties;
};

// The op gets party 0's inputs as shares, may mark the measured call with ctx.BeginOp / EndOp,
// and returns shares to open under "test-result" (nothing is opened if empty).
using Op = std::function<Result<Shares>(Engine&, const Shares&, PartyContext&)>;

// With the cluster's options as given (security mode, relay, test hooks); o.parties parties.
inline OpRun RunOpWith(const Field& field, const ClusterOptions& o, const std::vector<Fp>& inputs,
                       const Op& op) {
  const int n = o.parties;
  OpRun run;
  run.opened.resize(n);
  auto body = [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    std::vector<size_t> counts(n, 0);
    counts[0] = inputs.size();
    PA_ASSIGN_OR_RETURN(auto in, e.Input(counts, e.self() == 0 ? inputs : std::vector<Fp>{}));
    PA_ASSIGN_OR_RETURN(Shares out, op(e, in[0], ctx));
    if (!out.empty()) {
      PA_ASSIGN_OR_RETURN(run.opened[e.self()], e.Open(out, "test-result"));
    }
    return Status::Ok();
  };
  auto r = RunLocalCluster(field, o, body);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  if (r.ok()) run.parties = *r;
  return run;
}

inline OpRun RunOp(const Field& field, int n, const std::vector<Fp>& inputs, const Op& op,
                   RandomnessMode mode = RandomnessMode::kAuto, uint64_t seed = 7,
                   std::chrono::milliseconds receive_timeout = std::chrono::milliseconds(30000)) {
  ClusterOptions o;
  o.parties = n;
  o.seed = seed;
  o.engine.randomness = mode;
  o.engine.receive_timeout = receive_timeout;
  return RunOpWith(field, o, inputs, op);
}

inline void ExpectAllOk(const OpRun& r) {
  for (const auto& p : r.parties) EXPECT_TRUE(p.status.ok()) << p.status.ToString();
}

}  // namespace privauction::testkit
