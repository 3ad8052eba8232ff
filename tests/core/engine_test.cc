// The engine over the in-memory transport: rounds and reveals accounting, private outputs,
// deadlines, and agreed aborts under dropped and corrupted frames (the mailbox and the abort
// payload: mailbox_test.cc).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "privauction/comparison.h"
#include "privauction/in_memory_transport.h"
#include "privauction/local_cluster.h"
#include "privauction/mailbox.h"
#include "privauction/wire.h"

namespace privauction {
namespace {

using namespace std::chrono_literals;
const Field kField = Field::Mersenne127();

TEST(Wire, ElementsRoundTripAndRejectMalformed) {
  std::vector<Fp> v = {kField.FromInt(-1), kField.FromInt(0), kField.FromInt(42)};
  Bytes b = EncodeElements(kField, v);
  auto back = DecodeElements(kField, b, 3);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, v);
  EXPECT_EQ(DecodeElements(kField, b, 2).status().code(), StatusCode::kDataLoss);
  Bytes short_b(b.begin(), b.end() - 1);
  EXPECT_EQ(DecodeElements(kField, short_b, 3).status().code(), StatusCode::kDataLoss);
  Bytes big = b;
  for (int i = 4; i < 4 + 16; ++i) big[i] = 0xff;  // 2^128 - 1 >= p
  EXPECT_EQ(DecodeElements(kField, big, 3).status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(DecodeElements(kField, Bytes{1, 0}, 0).status().code(), StatusCode::kDataLoss);
}

TEST(Engine, OpenToRevealsOnlyToTheReceiverAndIsLogged) {
  ClusterOptions o;
  o.parties = 5;
  std::vector<std::vector<Fp>> got(5);
  auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    std::vector<size_t> counts(5, 1);
    PA_ASSIGN_OR_RETURN(auto in, e.Input(counts, {kField.FromInt(100 + e.self())}));
    // Party i learns party (i + 1)'s input only.
    for (int to = 0; to < 5; ++to) {
      PA_ASSIGN_OR_RETURN(auto v, e.OpenTo(to, in[(to + 1) % 5], "neighbour"));
      if (e.self() == to) got[to] = v;
      else if (!v.empty()) return Status::Internal("non-receiver got a value");
    }
    return Status::Ok();
  });
  ASSERT_TRUE(r.ok());
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE((*r)[i].status.ok()) << (*r)[i].status.ToString();
    ASSERT_EQ(got[i].size(), 1u);
    EXPECT_EQ(kField.ToSigned(got[i][0]), 100 + (i + 1) % 5);
    const auto& rev = (*r)[i].reveals;
    ASSERT_EQ(rev.size(), 5u);
    for (int to = 0; to < 5; ++to) {
      EXPECT_EQ(rev[to].label, "neighbour");
      EXPECT_EQ(rev[to].to, to);
      EXPECT_EQ(rev[to].count, 1u);
    }
  }
}

TEST(Engine, InputChecksCounts) {
  ClusterOptions o;
  o.parties = 3;
  auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
    auto in = ctx.engine().Input({1, 1}, {kField.One()});
    return in.ok() ? Status::Internal("accepted") : Status::Ok();
  });
  ASSERT_TRUE(r.ok());
  for (const auto& out : *r) EXPECT_TRUE(out.status.ok());
}

TEST(Engine, RefusesThresholdZeroUnlessAllowed) {
  ClusterOptions o;
  o.parties = 2;
  auto r = RunLocalCluster(kField, o, [](PartyContext&) { return Status::Ok(); });
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  o.test_hooks.allow_t0 = true;
  EXPECT_TRUE(RunLocalCluster(kField, o, [](PartyContext&) { return Status::Ok(); }).ok());
}

TEST(Engine, TestHookAllowT0IsRefusedWithASessionSetUp) {
  // RunParties with a set-up step is how real sessions (e.g. over the TLS mesh) run.
  ClusterOptions o;
  o.parties = 2;
  o.test_hooks.allow_t0 = true;
  InMemoryNetwork net(2);
  std::vector<Transport*> transports = {&net.endpoint(0), &net.endpoint(1)};
  auto r = RunParties(kField, o, transports, [](PartyContext&) { return Status::Ok(); },
                      [](int, Transport&) { return Status::Ok(); });
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("test hook allow_t0"), std::string::npos)
      << r.status().message();
}

TEST(Engine, PrssAndInteractiveGiveConsistentRandomness) {
  for (auto [prf, mode] : {std::pair{PrfKind::kAes128, RandomnessMode::kPrss},
                           std::pair{PrfKind::kAes128, RandomnessMode::kInteractive},
                           std::pair{PrfKind::kChaCha20, RandomnessMode::kPrss},
                           std::pair{PrfKind::kChaCha20, RandomnessMode::kInteractive}}) {
    SCOPED_TRACE(PrfKindName(prf));
    ClusterOptions o;
    o.parties = 7;
    o.engine.randomness = mode;
    o.engine.prf = prf;
    std::vector<std::vector<Fp>> opened(7);
    auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
      PA_ASSIGN_OR_RETURN(Shares s, ctx.engine().Random(64));
      PA_ASSIGN_OR_RETURN(opened[ctx.engine().self()], ctx.engine().Open(s, "random"));
      return Status::Ok();
    });
    ASSERT_TRUE(r.ok());
    for (int i = 0; i < 7; ++i) {
      ASSERT_TRUE((*r)[i].status.ok()) << (*r)[i].status.ToString();
      EXPECT_EQ(opened[i], opened[0]);  // opening checks all 7 shares lie on one polynomial
      EXPECT_EQ((*r)[i].uses_prss, mode == RandomnessMode::kPrss);
    }
    // Distinct values (64 random 127-bit elements collide with negligible probability).
    auto v = opened[0];
    std::sort(v.begin(), v.end(), [](Fp a, Fp b) { return a.v < b.v; });
    EXPECT_EQ(std::adjacent_find(v.begin(), v.end()), v.end());
  }
}

// EngineStats::prf_bytes and prg_bytes, exactly, on N = 3, t = 1 in GF(2^127 - 1) (16 bytes per
// PRF output, 32 per Prg element):
//   set-up: no PRF; the Prg gives 16 bytes per pairwise key (N - 1) and per PRSS key the party
//     deals (party 0 deals r_{1} and r_{2}, party 1 r_{0}, party 2 none);
//   PRSS Random(c): c outputs of each of C(2, 1) = 2 keys; RandomIntegers the same;
//   interactive Random(c): B = c / (N - t) seeded values to its t = 1 seeded peer and B from
//     the one dealer it is the seeded peer of, and B random anchors from the Prg;
//   a zero sharing of degree N - 1 (FusedRound's third operand): one output of each of the
//     N - 1 pairwise keys per value;
//   Input of one value: t = 1 random coefficient from the Prg.
// And both grow with work: a second batch adds as much again.
TEST(Engine, CountsPrfAndPrgBytesExactly) {
  for (PrfKind prf : {PrfKind::kAes128, PrfKind::kChaCha20}) {
    for (RandomnessMode mode : {RandomnessMode::kPrss, RandomnessMode::kInteractive}) {
      SCOPED_TRACE(std::string(PrfKindName(prf)) +
                   (mode == RandomnessMode::kPrss ? " prss" : " interactive"));
      ClusterOptions o;
      o.parties = 3;
      o.engine.randomness = mode;
      o.engine.prf = prf;
      const bool prss = mode == RandomnessMode::kPrss;
      std::vector<std::vector<EngineStats>> at(3);
      auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
        Engine& e = ctx.engine();
        auto& mark = at[e.self()];
        mark.push_back(e.stats());  // after set-up
        PA_ASSIGN_OR_RETURN(Shares a, e.Random(100));
        mark.push_back(e.stats());
        PA_ASSIGN_OR_RETURN(Shares b, e.Random(100));
        mark.push_back(e.stats());
        PA_ASSIGN_OR_RETURN(auto fused, e.FusedRound({}, {}, Shares(a.begin(), a.begin() + 10)));
        mark.push_back(e.stats());
        PA_ASSIGN_OR_RETURN(auto in, e.Input({1, 1, 1}, {kField.FromInt(e.self())}));
        mark.push_back(e.stats());
        if (prss) {
          PA_ASSIGN_OR_RETURN(Shares z, e.RandomIntegers(10, 40));
          mark.push_back(e.stats());
        }
        return Status::Ok();
      });
      ASSERT_TRUE(r.ok());
      const uint64_t setup_prg[3] = {prss ? 64u : 32u, prss ? 48u : 32u, 32u};
      for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE((*r)[i].status.ok()) << (*r)[i].status.ToString();
        const auto& m = at[i];
        ASSERT_EQ(m.size(), prss ? 6u : 5u);
        EXPECT_EQ(m[0].prf_bytes, 0u) << i;
        EXPECT_EQ(m[0].prg_bytes, setup_prg[i]) << i;
        const uint64_t random_prf = prss ? 100 * 2 * 16 : 2 * 50 * 16;
        const uint64_t random_prg = prss ? 0 : 50 * 32;
        EXPECT_EQ(m[1].prf_bytes - m[0].prf_bytes, random_prf) << i;
        EXPECT_EQ(m[1].prg_bytes - m[0].prg_bytes, random_prg) << i;
        EXPECT_EQ(m[2].prf_bytes - m[1].prf_bytes, random_prf) << i;  // grows with work
        EXPECT_EQ(m[2].prg_bytes - m[1].prg_bytes, random_prg) << i;
        EXPECT_EQ(m[3].prf_bytes - m[2].prf_bytes, 10u * 2 * 16) << i;
        EXPECT_EQ(m[3].prg_bytes - m[2].prg_bytes, 0u) << i;
        EXPECT_EQ(m[4].prf_bytes - m[3].prf_bytes, 0u) << i;
        EXPECT_EQ(m[4].prg_bytes - m[3].prg_bytes, 32u) << i;
        if (prss) {
          EXPECT_EQ(m[5].prf_bytes - m[4].prf_bytes, 10u * 2 * 16) << i;
        }
        // The session's totals (Finish draws nothing) and the op window agree.
        EXPECT_EQ((*r)[i].total_stats.prf_bytes, m.back().prf_bytes) << i;
        EXPECT_EQ((*r)[i].total_stats.prg_bytes, m.back().prg_bytes) << i;
      }
    }
  }
}

// A comparison batch where one party misbehaves from some step on; every party must return the
// same abort, well within a bounded time.
std::vector<PartyOutcome> RunWithFault(int n, int bad, FaultPlan plan) {
  ClusterOptions o;
  o.parties = n;
  // Long enough that a party starved of CPU on a loaded machine is not mistaken for the
  // faulty one (the deadline is what decides whom a timeout blames).
  o.engine.receive_timeout = 1500ms;
  o.engine.abort_grace = 300ms;
  o.faults.assign(n, FaultPlan{});
  o.faults[bad] = plan;
  auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    std::vector<size_t> counts(n, 0);
    counts[0] = 20;
    std::vector<Fp> mine;
    if (e.self() == 0) for (int k = 0; k < 20; ++k) mine.push_back(kField.FromInt(k - 10));
    PA_ASSIGN_OR_RETURN(auto in, e.Input(counts, mine));
    Shares a(in[0].begin(), in[0].begin() + 10), b(in[0].begin() + 10, in[0].end());
    PA_ASSIGN_OR_RETURN(Shares lt, LessThan(e, a, b, ComparisonParams{}));
    PA_ASSIGN_OR_RETURN(auto v, e.Open(lt, "result"));
    return Status::Ok();
  });
  EXPECT_TRUE(r.ok());
  return *r;
}

void ExpectSameAbort(const std::vector<PartyOutcome>& outs, int culprit, StatusCode cause) {
  ASSERT_FALSE(outs.empty());
  for (const auto& o : outs) {
    ASSERT_EQ(o.status.code(), StatusCode::kAborted) << o.status.ToString();
    EXPECT_EQ(o.status.message(), outs[0].status.message());
    EXPECT_EQ(*o.status.abort_info(), *outs[0].status.abort_info());
  }
  EXPECT_EQ(outs[0].status.abort_info()->culprit, culprit);
  EXPECT_EQ(outs[0].status.abort_info()->cause, cause);
}

TEST(EngineFaults, DroppedFramesEndInOneAgreedAbort) {
  for (int n : {3, 5}) {
    for (uint64_t step : {3u, 4u, 7u, 10u}) {  // steps where the faulty party sends (2 = input, party 0 only)
      FaultPlan plan;
      plan.drop_from_step = step;
      plan.silent = true;  // like a crashed process
      const auto t0 = Clock::now();
      auto outs = RunWithFault(n, n - 1, plan);
      EXPECT_LT(Clock::now() - t0, 10s);
      ExpectSameAbort(outs, n - 1, StatusCode::kDeadlineExceeded);
      EXPECT_EQ(outs[0].status.abort_info()->step, step);
    }
  }
}

TEST(EngineFaults, FramesDroppedToOnePeerOnly) {
  FaultPlan plan;
  plan.drop_from_step = 5;
  plan.drop_to = 1u << 0;  // only party 0 misses party 2's frames
  auto outs = RunWithFault(3, 2, plan);
  ExpectSameAbort(outs, 2, StatusCode::kDeadlineExceeded);
}

TEST(EngineFaults, CorruptedFrameEndsInOneAgreedAbort) {
  for (uint64_t step : {3u, 4u, 6u, 9u}) {
    FaultPlan plan;
    plan.corrupt_at_step = step;
    auto outs = RunWithFault(5, 1, plan);
    ExpectSameAbort(outs, 1, StatusCode::kDataLoss);
    EXPECT_EQ(outs[0].status.abort_info()->step, step);
  }
}

TEST(EngineFaults, AbortMessagesNameNoSecrets) {
  FaultPlan plan;
  plan.corrupt_at_step = 3;
  auto outs = RunWithFault(3, 0, plan);
  // Only ids and steps, the same on every party: the blamed party and the one that saw it
  // (party 1 or 2, whichever's abort the other heard before reading the bad frame itself).
  const std::string first = outs[0].status.message();
  EXPECT_TRUE(first == "session 1 aborted at step 3: malformed frame from party 0 (reported by party 1)" ||
              first == "session 1 aborted at step 3: malformed frame from party 0 (reported by party 2)")
      << first;
  for (const auto& o : outs) EXPECT_EQ(o.status.message(), first);
}

}  // namespace
}  // namespace privauction
