// The auction's private output, as the receiving robot sees it: every party's frame of the
// "assignment" round is recorded on the wire and reconstructed, so the test sees exactly what a
// robot learns, not what RunAuction chooses to return. A robot without a real task (n > m) must
// receive one public "no task" value, whatever the other robots' rows are. Only counts and
// task indices are printed, never valuations.
#include <gtest/gtest.h>

#include <map>
#include <mutex>
#include <random>

#include "privauction/auction.h"
#include "privauction/in_memory_transport.h"
#include "privauction/local_cluster.h"
#include "privauction/wire.h"

namespace privauction {
namespace {

using Values = std::vector<std::vector<int64_t>>;

// Passes everything through to `inner` and keeps a copy of every data frame received.
class RecordingTransport : public Transport {
 public:
  explicit RecordingTransport(Transport& inner) : inner_(inner) {}
  int self() const override { return inner_.self(); }
  int parties() const override { return inner_.parties(); }
  Status Send(int to, uint64_t session, uint64_t step, Bytes payload) override {
    return inner_.Send(to, session, step, std::move(payload));
  }
  Result<Bytes> Receive(int from, uint64_t session, uint64_t step,
                        Clock::time_point deadline) override {
    Result<Bytes> r = inner_.Receive(from, session, step, deadline);
    if (r.ok()) {
      std::lock_guard<std::mutex> lock(mu_);
      received_[{step, from}] = *r;
    }
    return r;
  }
  void SendAbort(uint64_t session, const Bytes& encoded_abort) override {
    inner_.SendAbort(session, encoded_abort);
  }
  std::vector<std::pair<int, Bytes>> CollectAborts(uint64_t session,
                                                   Clock::time_point until) override {
    return inner_.CollectAborts(session, until);
  }
  void EndSession(uint64_t session) override { inner_.EndSession(session); }

  // The frame `from` sent at `step`, or empty.
  Bytes At(uint64_t step, int from) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = received_.find({step, from});
    return it == received_.end() ? Bytes{} : it->second;
  }

 private:
  Transport& inner_;
  std::mutex mu_;
  std::map<std::pair<uint64_t, int>, Bytes> received_;
};

struct OutputRun {
  Status status;
  std::vector<std::optional<int>> tasks;  // as RunAuction returned them
  std::vector<int64_t> received;          // per robot: the value reconstructed off the wire
};

// Runs the auction (no helpers) and reconstructs each robot's private output from the shares
// the other parties sent it in the assignment round (the last round of RunAuction).
OutputRun RunAndReconstruct(const Values& v, uint64_t seed) {
  const int n = static_cast<int>(v.size());
  const int m = static_cast<int>(v[0].size());
  const Field& field = Field::Mersenne127();
  InMemoryNetwork net(n);
  std::vector<std::unique_ptr<RecordingTransport>> rec;
  std::vector<Transport*> transports;
  for (int i = 0; i < n; ++i) {
    rec.push_back(std::make_unique<RecordingTransport>(net.endpoint(i)));
    transports.push_back(rec.back().get());
  }
  ClusterOptions o;
  o.parties = n;
  o.seed = seed;
  o.engine.session = seed;
  o.engine.receive_timeout = std::chrono::milliseconds(60000);
  AuctionParams p;
  p.ell = 6;
  OutputRun run;
  run.tasks.resize(n);
  std::vector<uint64_t> output_step(n, 0);
  std::mutex mu;
  auto r = RunParties(field, o, transports, [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    PA_ASSIGN_OR_RETURN(AuctionOutcome out, RunAuction(e, AuctionShape{n, m}, p, v[e.self()]));
    std::lock_guard<std::mutex> lock(mu);
    run.tasks[e.self()] = out.task;
    output_step[e.self()] = e.stats().rounds;  // one step per round: the assignment round
    return Status::Ok();
  });
  if (!r.ok()) {
    run.status = r.status();
    return run;
  }
  for (const auto& out : *r) {
    if (!out.status.ok() && run.status.ok()) run.status = out.status;
  }
  if (!run.status.ok()) return run;
  Result<Shamir> shamir = Shamir::Create(field, n, (n - 1) / 2);
  if (!shamir.ok()) {
    run.status = shamir.status();
    return run;
  }
  for (int i = 0; i < n; ++i) {
    PartySet others = AllParties(n) & ~(PartySet{1} << i);
    std::vector<Fp> shares;
    for (int j : Members(others)) {
      Result<std::vector<Fp>> d = DecodeElements(field, rec[i]->At(output_step[i], j), 1);
      if (!d.ok()) {
        run.status = d.status();
        return run;
      }
      shares.push_back((*d)[0]);
    }
    Result<Fp> value = shamir->Reconstruct(others, shares);
    if (!value.ok()) {
      run.status = value.status();
      return run;
    }
    run.received.push_back(static_cast<int64_t>(field.ToSigned(*value)));
  }
  return run;
}

TEST(AuctionOutput, RobotWithoutTaskReceivesOnePublicValueWhateverTheOtherRows) {
  // 4 robots, 2 tasks: robot 3's row is fixed and low, so an optimum never gives it a real task;
  // the other rows vary, and of robots 0..2 one more goes without. Before the fix each robot
  // without a task learned which padding column (2 or 3) it got, which depends on the others.
  std::mt19937_64 g(11);
  std::uniform_int_distribution<int64_t> value(2, 20);
  std::map<int64_t, int> seen;  // what robot 3 received, over the instances
  int losers = 0;
  for (int instance = 0; instance < 8; ++instance) {
    Values v(4, std::vector<int64_t>(2, 1));
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 2; ++j) v[i][j] = value(g);
    }
    OutputRun run = RunAndReconstruct(v, 100 + instance);
    ASSERT_TRUE(run.status.ok()) << run.status.ToString();
    ASSERT_FALSE(run.tasks[3].has_value());
    ++seen[run.received[3]];
    for (int i = 0; i < 4; ++i) {
      if (run.tasks[i].has_value()) {
        EXPECT_EQ(run.received[i], *run.tasks[i]) << "robot " << i;
      } else {
        ++losers;
        EXPECT_EQ(run.received[i], 2) << "robot " << i << " received a padding column's index";
      }
    }
  }
  EXPECT_EQ(losers, 16);
  EXPECT_EQ(seen.size(), 1u) << "robot 3's output depends on the other rows: it received "
                             << seen.size() << " different values";
}

// ---------------------------------------------------------------- kappa

// CheckAuctionSetup on an engine of `parties` parties (nothing runs).
Status CheckSetup(int parties, const AuctionShape& shape, const AuctionParams& p) {
  Result<Shamir> shamir = Shamir::Create(Field::Mersenne127(), parties, (parties - 1) / 2);
  if (!shamir.ok()) return shamir.status();
  InMemoryNetwork net(parties);
  Prg rng = Prg::FromSeed(0);
  Engine e(*shamir, net.endpoint(0), rng, EngineOptions{});
  return CheckAuctionSetup(e, shape, p);
}

TEST(AuctionSetup, KappaBelowFortyIsRefusedOutsideTests) {
  AuctionParams p;
  p.ell = 16;
  p.kappa = 39;
  const Status s = CheckSetup(3, AuctionShape{3, 3}, p);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("kappa must be at least 40"), std::string::npos) << s.message();
  p.test_hooks.allow_small_kappa = true;
  EXPECT_TRUE(CheckSetup(3, AuctionShape{3, 3}, p).ok());
  p = AuctionParams{};
  p.kappa = kMinKappa;
  EXPECT_TRUE(CheckSetup(3, AuctionShape{3, 3}, p).ok());
}

TEST(AuctionSetup, DefaultKappaFitsTheFieldForDefaultShapes) {
  // p = 2^127 - 1 must hold the compared values plus the kappa-bit masks (and the PRSS slack)
  // for fleets up to 12 parties, at the daemon's default 16 value bits and the core's 32.
  EXPECT_GE(kDefaultKappa, kMinKappa);
  for (AuctionAlgorithm alg : {AuctionAlgorithm::kBertsekas, AuctionAlgorithm::kPaper}) {
    for (int ell : {16, 32}) {
      for (int n : {3, 5, 7, 10, 12}) {
        AuctionParams p;
        p.algorithm = alg;
        p.ell = ell;
        const Status s = CheckSetup(n, AuctionShape{n, n}, p);
        EXPECT_TRUE(s.ok()) << "n = " << n << ", ell = " << ell << ": " << s.ToString();
      }
    }
  }
}

// The retry rule's mark (Engine::outputs_begun, doc/threat-model.md "Retries"): a clean run
// passes it on every party; a party lost mid-auction (silent from step 10 on, as a crashed
// process) leaves every party's run failed before it, so none may hold an output.
TEST(AuctionOutput, OutputsBeginOnlyAfterEveryPartyReachedThem) {
  const Values v = {{5, 1, 3}, {2, 8, 1}, {4, 4, 9}};
  for (const bool fault : {false, true}) {
    ClusterOptions o;
    o.parties = 4;  // 3 robots + 1 helper
    o.engine.receive_timeout = std::chrono::milliseconds(3000);
    if (fault) {
      o.faults.resize(4);
      o.faults[1].drop_from_step = 10;
      o.faults[1].silent = true;
    }
    std::mutex mu;
    std::vector<int> begun(4, -1);
    auto r = RunLocalCluster(Field::Mersenne127(), o, [&](PartyContext& ctx) -> Status {
      Engine& e = ctx.engine();
      const int me = e.self();
      AuctionParams p;
      p.ell = 8;
      auto out = RunAuction(e, AuctionShape{3, 3}, p, me < 3 ? v[me] : std::vector<int64_t>{});
      std::lock_guard<std::mutex> lock(mu);
      begun[me] = e.outputs_begun() ? 1 : 0;
      return out.status();
    });
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ((*r)[k].status.ok(), !fault) << "party " << k;
      EXPECT_EQ(begun[k], fault ? 0 : 1) << "party " << k << (fault ? " (fault)" : "");
    }
  }
}

}  // namespace
}  // namespace privauction

namespace privauction {
namespace {

// AuctionParams::progress_iterations: after a clean run it holds the outcome's iteration count
// on every party; a run aborted mid-auction (a party silent from three quarters of the clean
// run's rounds on, which is inside the iterations) still says how many iterations had begun,
// at least one, and no more than the clean run took.
TEST(AuctionProgress, TheCounterHoldsTheIterationsBegunAlsoAfterAnAbort) {
  const Values v = {{5, 1, 3}, {2, 8, 1}, {4, 4, 9}};
  int clean_iterations = 0;
  uint64_t clean_rounds = 0;
  for (const bool fault : {false, true}) {
    ClusterOptions o;
    o.parties = 4;
    o.engine.receive_timeout = std::chrono::milliseconds(3000);
    if (fault) {
      ASSERT_GT(clean_rounds, 8u);
      o.faults.resize(4);
      o.faults[1].drop_from_step = clean_rounds * 3 / 4;
      o.faults[1].silent = true;
    }
    std::mutex mu;
    std::vector<int> counted(4, -1), outcome(4, -1);
    auto r = RunLocalCluster(Field::Mersenne127(), o, [&](PartyContext& ctx) -> Status {
      Engine& e = ctx.engine();
      const int me = e.self();
      std::atomic<int> progress{0};
      AuctionParams p;
      p.ell = 8;
      p.progress_iterations = &progress;
      auto out = RunAuction(e, AuctionShape{3, 3}, p, me < 3 ? v[me] : std::vector<int64_t>{});
      std::lock_guard<std::mutex> lock(mu);
      counted[me] = progress.load();
      if (out.ok()) outcome[me] = out->iterations;
      if (!fault) clean_rounds = e.stats().rounds;
      return out.status();
    });
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    for (int k = 0; k < 4; ++k) {
      if (!fault) {
        EXPECT_EQ(counted[k], outcome[k]) << "party " << k;
        EXPECT_GE(outcome[k], 1);
        clean_iterations = outcome[k];
      } else {
        EXPECT_FALSE((*r)[k].status.ok()) << "party " << k;
        EXPECT_GE(counted[k], 1) << "party " << k;
        EXPECT_LE(counted[k], clean_iterations) << "party " << k;
      }
    }
  }
}

}  // namespace
}  // namespace privauction
