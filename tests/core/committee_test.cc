// Committee mode, N endpoints in one process: C committee members compute, the robots outside
// the committee are clients. Checks: the assignment is the independent exact optimum and the
// plaintext reference's; each robot learns only its own task (no "assignment" reveal to anyone
// else, in every member's log); a client's traffic is one frame each way per member; a lost
// client, a lost member and an invalid client row each end in one agreed abort that names the
// culprit. Only counts and indices are printed, never values.
#include "privauction/committee.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <random>

#include "exact_solver.h"
#include "privauction/auction.h"
#include "privauction/auction_plain.h"
#include "privauction/local_cluster.h"
#include "privauction/wire.h"

namespace privauction {
namespace {

using Values = std::vector<std::vector<int64_t>>;
using testing_exact::RectangularMax;

Values RandomValues(uint64_t seed, int n, int m, int64_t lo, int64_t hi) {
  std::mt19937_64 g(seed);
  Values v(n, std::vector<int64_t>(m));
  for (auto& row : v) {
    for (auto& x : row) x = lo + static_cast<int64_t>(g() % static_cast<uint64_t>(hi - lo + 1));
  }
  return v;
}

struct CommitteeRun {
  Status status;                       // the first failure, if any
  std::vector<Status> statuses;        // per endpoint
  std::vector<std::optional<int>> tasks;
  std::vector<int> iterations;         // per robot
  std::vector<PartyOutcome> outcomes;
};

struct RunSpec {
  RunSpec(int r, int h, std::vector<int> c) : robots(r), helpers(h), committee(std::move(c)) {}
  int robots = 0, helpers = 0;
  std::vector<int> committee;
  std::vector<FaultPlan> faults;
  std::chrono::milliseconds timeout{60000};
  int bad_row_robot = -1;  // this robot submits a row of the wrong length
  Relay relay = Relay::kAllToAll;
};

CommitteeRun RunCommittee(const Values& v, const RunSpec& spec, AuctionParams p, uint64_t seed) {
  const int n = spec.robots, m = static_cast<int>(v[0].size());
  ClusterOptions o;
  o.parties = n + spec.helpers;
  o.committee = spec.committee;
  o.seed = seed;
  o.faults = spec.faults;
  o.engine.session = seed;
  o.engine.relay = spec.relay;
  o.engine.receive_timeout = spec.timeout;
  o.client_output_timeout = spec.timeout * 4;
  CommitteeRun run;
  run.tasks.resize(n);
  run.iterations.resize(n, -1);
  std::mutex mu;
  auto row_of = [&](int r) {
    std::vector<int64_t> row = v[r];
    if (r == spec.bad_row_robot) row.push_back(0);
    return row;
  };
  auto record = [&](int r, const AuctionOutcome& out) {
    std::lock_guard<std::mutex> lock(mu);
    run.tasks[r] = out.task;
    run.iterations[r] = out.iterations;
  };
  auto r = RunLocalCluster(
      Field::Mersenne127(), o,
      [&](PartyContext& ctx) -> Status {
        Engine& e = ctx.engine();
        const int me = e.endpoint(e.self());
        const std::vector<int64_t> row = me < n ? row_of(me) : std::vector<int64_t>{};
        PA_ASSIGN_OR_RETURN(AuctionOutcome out, RunAuction(e, AuctionShape{n, m}, p, row));
        if (me < n) record(me, out);
        return Status::Ok();
      },
      [&](CommitteeClient& client) -> Status {
        PA_ASSIGN_OR_RETURN(AuctionOutcome out,
                            RunAuctionClient(client, AuctionShape{n, m}, p, row_of(client.self())));
        record(client.self(), out);
        return Status::Ok();
      });
  if (!r.ok()) {
    run.status = r.status();
    return run;
  }
  run.outcomes = *r;
  for (const auto& out : *r) {
    run.statuses.push_back(out.status);
    if (!out.status.ok() && run.status.ok()) run.status = out.status;
  }
  return run;
}

bool InCommittee(const std::vector<int>& c, int x) {
  return std::find(c.begin(), c.end(), x) != c.end();
}

// Every member's log: each robot's assignment to that robot only, once, one value; a client
// input from every client; nothing else but public bits opened to all.
void CheckReveals(const CommitteeRun& run, const RunSpec& spec) {
  for (int k : spec.committee) {
    const auto& log = run.outcomes[k].reveals;
    std::vector<int> assignment(spec.robots, 0), inputs(spec.robots, 0);
    for (const RevealRecord& rec : log) {
      if (rec.input) {
        ASSERT_EQ(rec.label, "client input");
        ASSERT_GE(rec.to, 0);
        ASSERT_LT(rec.to, spec.robots);
        EXPECT_FALSE(InCommittee(spec.committee, rec.to));
        ++inputs[rec.to];
      } else if (rec.label == "assignment") {
        ASSERT_GE(rec.to, 0) << "an assignment was opened to everyone";
        ASSERT_LT(rec.to, spec.robots) << "an assignment went to a helper";
        EXPECT_EQ(rec.count, 1u);
        ++assignment[rec.to];
      } else {
        EXPECT_EQ(rec.to, -1) << rec.label << " opened to one party";
        EXPECT_EQ(rec.count, 1u) << rec.label;
      }
    }
    for (int r = 0; r < spec.robots; ++r) {
      EXPECT_EQ(assignment[r], 1) << "member " << k << ", robot " << r;
      EXPECT_EQ(inputs[r], InCommittee(spec.committee, r) ? 0 : 1) << "member " << k;
    }
  }
}

struct Case {
  int robots, helpers;
  std::vector<int> committee;
  int tasks;
};

class CommitteeAuction : public ::testing::TestWithParam<Case> {};

// Two instances per shape: 0 with all-to-all, all pairs and reduced squares on values in
// [-3, 3] (many ties: the costly one, 22 s at 12 robots and C = 5 here), 1 with the king relay,
// tournaments and direct squares on [0, 60]. Under the sanitizers and under qemu
// (scripts/test-cross sets PRIVAUCTION_AUCTION_MAX_ROBOTS) only instance 1 runs.
int FirstInstance() {
#if defined(__SANITIZE_ADDRESS__)
  return 1;
#else
  return std::getenv("PRIVAUCTION_AUCTION_MAX_ROBOTS") != nullptr ? 1 : 0;
#endif
}

TEST_P(CommitteeAuction, ExactOptimumAndOnlyOwnTask) {
  const Case& c = GetParam();
  for (int inst = FirstInstance(); inst < 2; ++inst) {
    const uint64_t seed = 7000 + 100 * c.robots + 10 * c.committee.size() + inst;
    const Values v = RandomValues(seed, c.robots, c.tasks, inst == 0 ? -3 : 0, inst == 0 ? 3 : 60);
    AuctionParams p;
    p.ell = 8;
    RunSpec spec(c.robots, c.helpers, c.committee);
    spec.relay = inst == 1 ? Relay::kKing : Relay::kAllToAll;
    if (inst == 1) p.variants = {ArgmaxMethod::kTournament, SquareOpening::kDirect};
    CommitteeRun run = RunCommittee(v, spec, p, seed);
    ASSERT_TRUE(run.status.ok()) << run.status.ToString();
    Result<PlainAuctionResult> ref =
        PlainBertsekas(v, p.ell, p.schedule, p.max_iterations, p.bertsekas);
    ASSERT_TRUE(ref.ok());
    i128 total = 0;
    std::vector<bool> used(c.tasks, false);
    for (int r = 0; r < c.robots; ++r) {
      EXPECT_EQ(run.tasks[r].value_or(-1), ref->assignment[r]) << "robot " << r;
      EXPECT_EQ(run.iterations[r], ref->iterations) << "robot " << r;
      if (run.tasks[r]) {
        EXPECT_FALSE(used[*run.tasks[r]]);
        used[*run.tasks[r]] = true;
        total += v[r][*run.tasks[r]];
      }
    }
    EXPECT_TRUE(total == RectangularMax(v));
    CheckReveals(run, spec);
    // A client sends one frame of m shares to each member and gets one of two values back.
    const size_t w = Field::Mersenne127().byte_width();
    const size_t C = c.committee.size();
    for (int r = 0; r < c.robots; ++r) {
      const PartyOutcome& out = run.outcomes[r];
      EXPECT_EQ(out.client, !InCommittee(c.committee, r));
      if (!out.client) continue;
      EXPECT_EQ(out.total_stats.messages_sent, C);
      EXPECT_EQ(out.total_stats.bytes_sent, C * (4 + c.tasks * w));
      EXPECT_EQ(out.total_stats.bytes_received, C * (4 + 2 * w));
    }
    std::printf("C = %zu, %d robots (%zu clients), %d tasks: optimum, %d iterations\n", C,
                c.robots, static_cast<size_t>(std::count_if(run.outcomes.begin(),
                                                             run.outcomes.end(),
                                                             [](auto& o) { return o.client; })),
                c.tasks, run.iterations[0]);
  }
}

// Committees of 3 and 5 with 2, 7 and 12 robots, robots inside and outside, with and without
// helpers in the committee.
INSTANTIATE_TEST_SUITE_P(
    Shapes, CommitteeAuction,
    ::testing::Values(Case{2, 2, {1, 2, 3}, 3}, Case{2, 4, {0, 2, 3, 4, 5}, 2},
                      Case{7, 1, {0, 3, 7}, 5}, Case{7, 1, {1, 2, 4, 6, 7}, 7},
                      Case{12, 0, {2, 5, 11}, 12}, Case{12, 3, {0, 3, 12, 13, 14}, 11}),
    [](const ::testing::TestParamInfo<Case>& info) {
      return "C" + std::to_string(info.param.committee.size()) + "_robots" +
             std::to_string(info.param.robots);
    });

// All endpoints must report the same abort, naming `culprit`.
void ExpectAgreedAbort(const CommitteeRun& run, int culprit, const std::vector<int>& skip) {
  std::optional<AbortInfo> first;
  for (size_t i = 0; i < run.statuses.size(); ++i) {
    if (std::find(skip.begin(), skip.end(), static_cast<int>(i)) != skip.end()) continue;
    const Status& s = run.statuses[i];
    ASSERT_EQ(s.code(), StatusCode::kAborted) << "endpoint " << i << ": " << s.ToString();
    ASSERT_TRUE(s.abort_info().has_value());
    EXPECT_EQ(s.abort_info()->culprit, culprit) << "endpoint " << i << ": " << s.ToString();
    if (!first) first = *s.abort_info();
    EXPECT_TRUE(*s.abort_info() == *first) << "endpoint " << i << ": " << s.ToString();
  }
}

TEST(CommitteeFaults, LostClientAbortsEveryoneNamingIt) {
  const Values v = RandomValues(1, 7, 5, 0, 20);
  RunSpec spec(7, 0, {0, 3, 5});
  spec.timeout = std::chrono::milliseconds(1500);
  spec.faults.resize(7);
  spec.faults[4].drop_from_step = 0;  // robot 4, a client, never gets its row out
  spec.faults[4].silent = true;
  AuctionParams p;
  p.ell = 6;
  CommitteeRun run = RunCommittee(v, spec, p, 11);
  ExpectAgreedAbort(run, 4, {4});
  EXPECT_EQ(run.statuses[0].abort_info()->cause, StatusCode::kDeadlineExceeded);
}

TEST(CommitteeFaults, LostMemberAbortsEveryoneNamingIt) {
  const Values v = RandomValues(2, 7, 5, 0, 20);
  RunSpec spec(7, 1, {0, 3, 7});
  spec.timeout = std::chrono::milliseconds(1500);
  spec.faults.resize(8);
  spec.faults[3].drop_from_step = 6;  // member 3 (a robot) goes silent mid-auction
  spec.faults[3].silent = true;
  AuctionParams p;
  p.ell = 6;
  CommitteeRun run = RunCommittee(v, spec, p, 12);
  ExpectAgreedAbort(run, 3, {3});
}

TEST(CommitteeFaults, InvalidClientRowAbortsBeforeAnythingIsShared) {
  const Values v = RandomValues(3, 4, 3, 0, 20);
  RunSpec spec(4, 1, {0, 1, 4});
  spec.bad_row_robot = 2;
  AuctionParams p;
  p.ell = 6;
  CommitteeRun run = RunCommittee(v, spec, p, 13);
  ExpectAgreedAbort(run, 2, {2});
  EXPECT_EQ(run.statuses[0].abort_info()->cause, StatusCode::kInvalidArgument);
  EXPECT_EQ(run.statuses[2].code(), StatusCode::kInvalidArgument);  // its own error
  EXPECT_EQ(run.outcomes[2].total_stats.messages_sent, 0u);
}

// The members stop at the iteration cap (every member at the same point, no engine abort):
// the clients hear of it at once, with the cause, instead of waiting out their output timeout
// (RunSpec's receive timeout times 4, here 4 minutes: a client that waited would fail the
// test's bound below).
TEST(CommitteeFaults, TheMembersIterationCapReachesTheClients) {
  const Values v = RandomValues(4, 5, 5, 0, 20);
  RunSpec spec(5, 1, {0, 2, 5});
  AuctionParams p;
  p.ell = 6;
  p.max_iterations = 1;
  const auto t0 = std::chrono::steady_clock::now();
  CommitteeRun run = RunCommittee(v, spec, p, 14);
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(run.statuses.size(), 6u);
  // A member says so itself, or has heard another member's announcement first.
  for (int member : {0, 2, 5}) {
    const Status& st = run.statuses[member];
    EXPECT_TRUE(st.code() == StatusCode::kResourceExhausted ||
                (st.abort_info() && st.abort_info()->cause == StatusCode::kResourceExhausted))
        << st.ToString();
  }
  for (int client : {1, 3, 4}) {
    ASSERT_TRUE(run.statuses[client].abort_info().has_value()) << run.statuses[client].ToString();
    EXPECT_EQ(run.statuses[client].abort_info()->cause, StatusCode::kResourceExhausted)
        << run.statuses[client].ToString();
    EXPECT_FALSE(run.tasks[client].has_value());
  }
  EXPECT_LT(secs, 60.0) << "the clients waited for outputs that never came";
}

TEST(CommitteeChecks, BadCommittees) {
  EXPECT_FALSE(CheckCommittee({0, 1}, 5).ok());
  EXPECT_FALSE(CheckCommittee({0, 2, 1}, 5).ok());
  EXPECT_FALSE(CheckCommittee({0, 1, 1}, 5).ok());
  EXPECT_FALSE(CheckCommittee({0, 1, 5}, 5).ok());
  EXPECT_TRUE(CheckCommittee({0, 1, 4}, 5).ok());
  ClusterOptions o;
  o.parties = 5;
  o.committee = {0, 1, 2};
  auto r = RunLocalCluster(Field::Mersenne127(), o, [](PartyContext&) { return Status::Ok(); });
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);  // clients need a body
}

// A client's shares reach the members as a degree-t sharing of its values, and the members'
// output shares reach only that client, which reconstructs them.
TEST(CommitteeClientIo, SharesInAndOut) {
  const Field f = Field::Mersenne127();
  ClusterOptions o;
  o.parties = 5;
  o.committee = {1, 2, 3};
  std::vector<Fp> got_in(3), got_out;
  std::mutex mu;
  auto r = RunLocalCluster(
      f, o,
      [&](PartyContext& ctx) -> Status {
        Engine& e = ctx.engine();
        PA_ASSIGN_OR_RETURN(auto rows, e.ReceiveClientInputs({0, 4}, 2));
        PA_ASSIGN_OR_RETURN(std::vector<Fp> opened, e.Open({f.Add(rows[0][0], rows[1][1])}, "sum"));
        {
          std::lock_guard<std::mutex> lock(mu);
          got_in[e.self()] = opened[0];
        }
        return e.SendClientOutputs({0, 4}, {{rows[0][1]}, {rows[1][0]}}, {f.FromInt(9)}, "out");
      },
      [&](CommitteeClient& c) -> Status {
        const int64_t base = c.self() == 0 ? 10 : 20;
        PA_RETURN_IF_ERROR(c.SendInputs({f.FromInt(base + 1), f.FromInt(base + 2)}));
        PA_ASSIGN_OR_RETURN(std::vector<Fp> v, c.ReceiveOutputs(1, 1));
        std::lock_guard<std::mutex> lock(mu);
        if (c.self() == 0) {
          EXPECT_TRUE(v[0] == f.FromInt(12));
        } else {
          EXPECT_TRUE(v[0] == f.FromInt(21));
        }
        EXPECT_TRUE(v[1] == f.FromInt(9));
        return Status::Ok();
      });
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  for (const auto& out : *r) EXPECT_TRUE(out.status.ok()) << out.status.ToString();
  for (const Fp& x : got_in) EXPECT_TRUE(x == f.FromInt(11 + 22));
  // Members talk among themselves only for the opening; clients sent 3 frames each.
  EXPECT_EQ((*r)[0].total_stats.messages_sent, 3u);
  EXPECT_EQ((*r)[0].total_stats.messages_received, 3u);
}

}  // namespace
}  // namespace privauction
