// Malicious security in the engine (Security::kMalicious, engine_verify.cc): N parties in one
// process, one of them cheating through FaultPlan's test hook (an error added to one element of
// its frames at one step, to some or all receivers). In malicious mode every honest party
// either outputs the right values or aborts with the integrity error, over randomised cheats;
// in semi-honest mode the same cheats deliver wrong values undetected (the contrast).
#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <string>

#include "privauction/comparison.h"
#include "privauction/local_cluster.h"
#include "privauction/preprocessing.h"

namespace privauction {
namespace {

const Field kField = Field::Mersenne127();

struct CheatRun {
  std::vector<PartyOutcome> outcomes;
  std::vector<std::vector<int64_t>> outputs;  // per party: the opened values
};

// Each party inputs x_i = 3 + i and y_i = 5 + 2 i. The body: z = x * y (one product round),
// w = z * z, squares of random values opened (OpenProducts), a masked opening of a random
// value plus z, then the reveal of z and w (Verify runs first).
std::vector<int64_t> Expected(int n) {
  std::vector<int64_t> v;
  for (int i = 0; i < n; ++i) v.push_back((3 + i) * (5 + 2 * i));
  for (int i = 0; i < n; ++i) v.push_back(v[i] * v[i]);
  return v;
}

using Body = std::function<Result<std::vector<Fp>>(Engine&)>;

CheatRun RunWith(int n, Security security, const std::vector<FaultPlan>& faults,
                 const Body& body, Relay relay = Relay::kAllToAll,
                 RandomnessMode randomness = RandomnessMode::kAuto,
                 const ClusterOptions::TestHooks& hooks = {}) {
  ClusterOptions o;
  o.test_hooks = hooks;
  o.parties = n;
  o.seed = 7;
  o.engine.security = security;
  o.engine.relay = relay;
  o.engine.randomness = randomness;
  o.engine.receive_timeout = std::chrono::milliseconds(5000);
  o.faults = faults;
  CheatRun run;
  run.outputs.resize(n);
  auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    PA_ASSIGN_OR_RETURN(std::vector<Fp> opened, body(e));
    for (const Fp& v : opened) {
      run.outputs[e.self()].push_back(static_cast<int64_t>(kField.ToSigned(v)));
    }
    return Status::Ok();
  });
  EXPECT_TRUE(r.ok());
  if (r.ok()) run.outcomes = std::move(r).value();
  return run;
}

CheatRun RunBody(int n, Security security, const std::vector<FaultPlan>& faults,
                 Relay relay = Relay::kAllToAll,
                 RandomnessMode randomness = RandomnessMode::kAuto) {
  return RunWith(n, security, faults, [n](Engine& e) -> Result<std::vector<Fp>> {
    const int me = e.self();
    std::vector<size_t> counts(n, 2);
    PA_ASSIGN_OR_RETURN(auto in, e.Input(counts, {kField.FromInt(3 + me), kField.FromInt(5 + 2 * me)}));
    Shares x, y;
    for (int i = 0; i < n; ++i) {
      x.push_back(in[i][0]);
      y.push_back(in[i][1]);
    }
    PA_ASSIGN_OR_RETURN(Shares z, e.Mul(x, y));
    PA_ASSIGN_OR_RETURN(Shares w, e.Mul(z, z));
    PA_ASSIGN_OR_RETURN(Shares rnd, e.Random(n));
    PA_ASSIGN_OR_RETURN(std::vector<Fp> sq, e.OpenProducts(rnd, rnd));
    PA_ASSIGN_OR_RETURN(std::vector<Fp> masked, e.OpenMasked(AddShares(kField, rnd, z)));
    (void)sq;
    (void)masked;
    Shares both = z;
    both.insert(both.end(), w.begin(), w.end());
    return e.Open(both, "products");
  }, relay, randomness);
}

// Comparisons: party i inputs a_i = 7 i - 10 and b_i = 3 - 2 i; the body opens [a_i < b_i]
// for every i, with masks from the preprocessing (its squares opened as `squares` says).
std::vector<int64_t> ExpectedLess(int n) {
  std::vector<int64_t> v;
  for (int i = 0; i < n; ++i) v.push_back(7 * i - 10 < 3 - 2 * i ? 1 : 0);
  return v;
}

CheatRun RunCompare(int n, Security security, const std::vector<FaultPlan>& faults,
                    SquareOpening squares, Relay relay = Relay::kAllToAll,
                    RandomnessMode randomness = RandomnessMode::kAuto) {
  return RunWith(n, security, faults, [n, squares](Engine& e) -> Result<std::vector<Fp>> {
    const int me = e.self(), bits = 17, kappa = 40;
    std::vector<size_t> counts(n, 2);
    PA_ASSIGN_OR_RETURN(auto in, e.Input(counts, {kField.FromInt(7 * me - 10),
                                                  kField.FromInt(3 - 2 * me)}));
    PA_ASSIGN_OR_RETURN(Preprocessed pre,
                        Preprocess(e, {MaskShape{static_cast<size_t>(n), bits - 1, kappa + 1}}, {},
                                   squares));
    MaskPool pool(std::move(pre.masks[0]));
    Shares diff;
    for (int i = 0; i < n; ++i) diff.push_back(kField.Sub(in[i][0], in[i][1]));
    PA_ASSIGN_OR_RETURN(Shares less, LessThanZero(e, diff, bits, pool));
    return e.Open(less, "comparisons");
  }, relay, randomness);
}

TEST(MaliciousEngine, HonestRunsGiveTheRightValuesAndVerifyEverything) {
  for (int n : {3, 5, 7}) {
    CheatRun run = RunBody(n, Security::kMalicious, {});
    ASSERT_EQ(run.outcomes.size(), static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      ASSERT_TRUE(run.outcomes[i].status.ok()) << run.outcomes[i].status.ToString();
      EXPECT_EQ(run.outputs[i], Expected(n));
      const EngineStats& s = run.outcomes[i].total_stats;
      // Before the squares' opening (the inputs and z, older than w's round), before the masked
      // opening (w, older than the squares' round), and before the reveal (the squares).
      EXPECT_EQ(s.verifications, 3u);
      EXPECT_EQ(s.verified_products, static_cast<uint64_t>(3 * n));  // z, w, the squares
      EXPECT_EQ(s.verified_inputs, static_cast<uint64_t>(2 * n));
    }
  }
}

TEST(MaliciousEngine, CostsTwoOrThreeRoundsPerCheckAndTwiceTheProductBytes) {
  const int n = 5;
  CheatRun semi = RunBody(n, Security::kSemiHonest, {});
  CheatRun mal = RunBody(n, Security::kMalicious, {});
  ASSERT_TRUE(semi.outcomes[0].status.ok() && mal.outcomes[0].status.ok());
  // Set-up's PRSS probe; two rounds for each check before an opening (their coins rode on the
  // product rounds before); three for the reveal's check (a coin of its own, as the squares'
  // round was the last). The products share their rounds.
  EXPECT_EQ(mal.outcomes[0].total_stats.rounds, semi.outcomes[0].total_stats.rounds + 8);
  EXPECT_GT(mal.outcomes[0].total_stats.bytes_sent, semi.outcomes[0].total_stats.bytes_sent);
}

TEST(MaliciousEngine, RefusesWhatItCannotVerify) {
  ClusterOptions o;
  o.parties = 3;
  o.engine.security = Security::kMalicious;
  auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    PA_ASSIGN_OR_RETURN(Shares a, e.Random(2));
    Shares local{kField.Mul(a[0], a[1])};
    Result<Shares> hand_built = e.Reshare(local);
    if (hand_built.ok() || hand_built.status().code() != StatusCode::kFailedPrecondition) {
      return Status::Internal("a hand-built reshare was accepted in malicious mode");
    }
    return Status::Ok();
  });
  ASSERT_TRUE(r.ok());
  for (const auto& out : *r) EXPECT_TRUE(out.status.ok()) << out.status.ToString();
  // Openings that are not checked against all N shares cannot be verified.
  o.engine.check_openings = false;
  auto unchecked = RunLocalCluster(kField, o, [](PartyContext&) { return Status::Ok(); });
  ASSERT_TRUE(unchecked.ok());
  EXPECT_EQ((*unchecked)[0].status.code(), StatusCode::kInvalidArgument);
  // Without PRSS a contributor's random integer could lie outside its range: RandomIntegers
  // refuses, and the masks take their high parts from verified bits.
  o.engine.check_openings = true;
  o.engine.randomness = RandomnessMode::kInteractive;
  auto interactive = RunLocalCluster(kField, o, [](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    if (!e.RandomIntegersFromBits()) return Status::Internal("integers should come from bits");
    Result<Shares> ints = e.RandomIntegers(2, 40);
    if (ints.ok() || ints.status().code() != StatusCode::kFailedPrecondition) {
      return Status::Internal("interactive random integers were dealt in malicious mode");
    }
    return Status::Ok();
  });
  ASSERT_TRUE(interactive.ok());
  for (const auto& out : *interactive) EXPECT_TRUE(out.status.ok()) << out.status.ToString();
}

// What one cheat did to the honest parties.
struct Verdict {
  int detected = 0;    // honest parties that aborted with the integrity error
  int other_abort = 0;  // honest parties that aborted otherwise
  int correct = 0;     // honest parties with the right values
  int wrong = 0;       // honest parties with wrong values and no abort: undetected
  std::string example;
};

Verdict Judge(const CheatRun& run, int cheater, int n,
             const std::vector<int64_t>& expected) {
  Verdict v;
  for (int i = 0; i < n; ++i) {
    if (i == cheater) continue;
    const Status& s = run.outcomes[i].status;
    if (!s.ok()) {
      if (s.message().find("integrity check failed") != std::string::npos) {
        ++v.detected;
      } else {
        ++v.other_abort;
      }
      if (v.example.empty()) v.example = s.ToString();
    } else if (run.outputs[i] == expected) {
      ++v.correct;
    } else {
      ++v.wrong;
    }
  }
  return v;
}

// The same cheat one step earlier: semi-honest mode has no set-up probe (or, without PRSS, no
// dealing of the check's randomness), so its rounds are one behind.
std::vector<FaultPlan> SemiHonestTwin(const std::vector<FaultPlan>& faults, int cheater) {
  std::vector<FaultPlan> semi(faults.size());
  semi[cheater] = faults[cheater];
  semi[cheater].test_cheat_step -= 1;
  return semi;
}

FaultPlan Cheat(uint64_t step, uint64_t to, uint64_t element, uint64_t delta,
                bool consistent = false) {
  FaultPlan p;
  p.test_cheat_consistent = consistent;
  p.test_cheat_step = step;
  p.test_cheat_to = to;
  p.test_cheat_element = element;
  p.test_cheat_delta = delta;
  return p;
}

// Steps: 1 is set-up; malicious mode adds the PRSS probe at 2. Then the input round (semi-honest
// 2, malicious 3) and the first product round (3, 4).
constexpr uint64_t kSetupStep = 1, kMaliciousInputStep = 3, kMaliciousFirstMul = 4;
TEST(MaliciousEngine, SemiHonestModeDeliversAWrongProductUndetected) {
  const int n = 5;
  std::vector<FaultPlan> faults(n);
  // The first product round: party 0 reshares a consistent sharing of its product plus 1000.
  faults[0] = Cheat(kMaliciousFirstMul - 1, ~uint64_t{0}, 1, 1000, true);
  CheatRun run = RunBody(n, Security::kSemiHonest, faults);
  Verdict v = Judge(run, 0, n, Expected(n));
  EXPECT_EQ(v.wrong, n - 1) << v.example;
}

TEST(MaliciousEngine, MaliciousModeCatchesTheSameCheat) {
  const int n = 5;
  std::vector<FaultPlan> faults(n);
  faults[0] = Cheat(kMaliciousFirstMul, ~uint64_t{0}, 1, 1000, true);  // the same cheat
  CheatRun run = RunBody(n, Security::kMalicious, faults);
  Verdict v = Judge(run, 0, n, Expected(n));
  EXPECT_EQ(v.detected, n - 1) << v.example;
  EXPECT_NE(v.example.find("integrity check failed at the check before a masked opening"), std::string::npos)
      << v.example;
}

TEST(MaliciousEngine, AnInconsistentInputSharingIsCaught) {
  const int n = 5;
  std::vector<FaultPlan> faults(n);
  faults[2] = Cheat(kMaliciousInputStep, uint64_t{1} << 4, 0, 77);  // the input round, to one
  CheatRun run = RunBody(n, Security::kMalicious, faults);
  Verdict v = Judge(run, 2, n, Expected(n));
  EXPECT_EQ(v.wrong, 0);
  EXPECT_EQ(v.correct, 0) << v.example;
  EXPECT_EQ(v.detected, n - 1) << v.example;
}

// Randomised cheats: party, step, receivers, element and error at random, over 3, 5 and 7
// parties. Malicious mode: no honest party ever outputs a wrong value. Semi-honest mode: some
// do (the problem malicious mode fixes).
TEST(MaliciousEngine, RandomisedCheatsAreNeverUndetected) {
  std::mt19937_64 gen(20261224);
  int runs = 0, detected_runs = 0, no_effect_runs = 0, semi_wrong_runs = 0;
  for (int n : {3, 5, 7}) {
    CheatRun honest = RunBody(n, Security::kMalicious, {});
    ASSERT_TRUE(honest.outcomes[0].status.ok());
    const uint64_t rounds = honest.outcomes[0].total_stats.rounds;
    for (int trial = 0; trial < 40; ++trial) {
      const int cheater = static_cast<int>(gen() % n);
      const uint64_t step = 1 + gen() % rounds;
      // The same error in every share a party deals of its own input changes its input, which
      // is its right; at the input round the cheat goes to one receiver.
      const bool everyone = step != kMaliciousInputStep && gen() % 2;
      const uint64_t to = everyone ? ~uint64_t{0} : uint64_t{1} << (gen() % n);
      const uint64_t delta = 1 + gen() % 1000000007;
      std::vector<FaultPlan> faults(n);
      faults[cheater] = Cheat(step, to, gen() % 64, delta, everyone && gen() % 2);
      CheatRun run = RunBody(n, Security::kMalicious, faults);
      Verdict v = Judge(run, cheater, n, Expected(n));
      ++runs;
      EXPECT_EQ(v.wrong, 0) << "n " << n << " cheater " << cheater << " step " << step;
      // Garbled set-up keys are refused as a malformed frame from the cheater, also detection.
      if (step != kSetupStep) {
        EXPECT_EQ(v.other_abort, 0) << v.example;
      }
      if (v.detected + v.other_abort > 0) ++detected_runs;
      if (v.correct == n - 1) ++no_effect_runs;
      // The same cheat without the checks (one round less: no PRSS probe at set-up).
      if (step < kMaliciousInputStep) continue;
      const std::vector<FaultPlan> semi_faults = SemiHonestTwin(faults, cheater);
      CheatRun semi = RunBody(n, Security::kSemiHonest, semi_faults);
      if (Judge(semi, cheater, n, Expected(n)).wrong > 0) ++semi_wrong_runs;
    }
  }
  // Most cheats change something (a cheater outside the resharers sends no product frames).
  EXPECT_GT(detected_runs, runs / 2);
  EXPECT_GT(semi_wrong_runs, 0);
  std::printf("randomised cheats: %d runs, %d detected, %d without effect, 0 undetected; "
              "semi-honest: %d delivered wrong values\n",
              runs, detected_runs, no_effect_runs, semi_wrong_runs);
}

// The same through the king relay: a king that sends back a wrong value, to one party or to
// all, is caught too (the check of what kings sent: every party's values the same, and each
// opening matching its shares), as is every other deviation. Honest runs are right.
TEST(MaliciousEngine, RandomisedCheatsThroughKingsAreNeverUndetected) {
  std::mt19937_64 gen(20261225);
  int runs = 0, detected_runs = 0;
  for (int n : {3, 5, 7}) {
    CheatRun honest = RunBody(n, Security::kMalicious, {}, Relay::kKing);
    ASSERT_TRUE(honest.outcomes[0].status.ok()) << honest.outcomes[0].status.ToString();
    ASSERT_EQ(honest.outputs[0], Expected(n));
    const uint64_t rounds = honest.outcomes[0].total_stats.rounds;
    for (int trial = 0; trial < 40; ++trial) {
      const int cheater = static_cast<int>(gen() % n);
      const uint64_t step = 2 + gen() % (rounds - 1);  // after set-up
      const bool everyone = step != kMaliciousInputStep && gen() % 2;
      const uint64_t to = everyone ? ~uint64_t{0} : uint64_t{1} << (gen() % n);
      std::vector<FaultPlan> faults(n);
      faults[cheater] = Cheat(step, to, gen() % 64, 1 + gen() % 1000000007, everyone && gen() % 2);
      CheatRun run = RunBody(n, Security::kMalicious, faults, Relay::kKing);
      Verdict v = Judge(run, cheater, n, Expected(n));
      ++runs;
      EXPECT_EQ(v.wrong, 0) << "n " << n << " cheater " << cheater << " step " << step;
      EXPECT_EQ(v.other_abort, 0) << v.example;
      if (v.detected > 0) ++detected_runs;
    }
  }
  EXPECT_GT(detected_runs, runs / 2);
  std::printf("king relay: %d cheats, %d detected, 0 undetected\n", runs, detected_runs);
}

// Interactive randomness (fleets past 12 computing peers): the random sharings, the MAC key and
// the check's coins and fresh values are dealt by the parties, so a cheater can also deal off
// its polynomial, or garble the dealings riding on the coin rounds. Randomised frame cheats on
// both bodies, both relays, 3, 4 (an even count: the reduced sharings are checked too) and 5
// parties: never a wrong value.
TEST(MaliciousEngine, RandomisedCheatsWithInteractiveRandomnessAreNeverUndetected) {
  std::mt19937_64 gen(20261225);
  int runs = 0, detected_runs = 0, semi_wrong_runs = 0;
  for (int n : {3, 4, 5}) {
    for (Relay relay : {Relay::kAllToAll, Relay::kKing}) {
      for (bool compare : {false, true}) {
        auto run_one = [&](Security security, const std::vector<FaultPlan>& faults) {
          return compare ? RunCompare(n, security, faults, SquareOpening::kDirect, relay,
                                      RandomnessMode::kInteractive)
                         : RunBody(n, security, faults, relay, RandomnessMode::kInteractive);
        };
        const std::vector<int64_t> expected = compare ? ExpectedLess(n) : Expected(n);
        CheatRun honest = run_one(Security::kMalicious, {});
        ASSERT_TRUE(honest.outcomes[0].status.ok()) << honest.outcomes[0].status.ToString();
        ASSERT_EQ(honest.outputs[0], expected);
        EXPECT_FALSE(honest.outcomes[0].uses_prss);
        const uint64_t rounds = honest.outcomes[0].total_stats.rounds;
        for (int trial = 0; trial < 12; ++trial) {
          const int cheater = static_cast<int>(gen() % n);
          const uint64_t step = 2 + gen() % (rounds - 1);  // after the key exchange
          const bool everyone = step != kMaliciousInputStep && gen() % 2;
          const uint64_t to = everyone ? ~uint64_t{0} : uint64_t{1} << (gen() % n);
          std::vector<FaultPlan> faults(n);
          faults[cheater] = Cheat(step, to, gen() % 256, 1 + gen() % 1000000007,
                                  everyone && gen() % 2);
          CheatRun run = run_one(Security::kMalicious, faults);
          Verdict v = Judge(run, cheater, n, expected);
          ++runs;
          EXPECT_EQ(v.wrong, 0) << "n " << n << " cheater " << cheater << " step " << step
                                << (relay == Relay::kKing ? " king" : " all-to-all")
                                << (compare ? " comparisons" : " products");
          EXPECT_EQ(v.other_abort, 0) << v.example;
          if (v.detected > 0) ++detected_runs;
          if (step < kMaliciousInputStep) continue;
          const std::vector<FaultPlan> semi_faults = SemiHonestTwin(faults, cheater);
          if (Judge(run_one(Security::kSemiHonest, semi_faults), cheater, n, expected).wrong > 0) {
            ++semi_wrong_runs;
          }
        }
      }
    }
  }
  EXPECT_GT(detected_runs, runs / 2);
  EXPECT_GT(semi_wrong_runs, 0);
  std::printf("interactive randomness: %d cheats, %d detected, 0 undetected; semi-honest: %d "
              "delivered wrong values\n",
              runs, detected_runs, semi_wrong_runs);
}

// Why malicious mode without PRSS makes its masks' high parts from bits: a contributor of an
// interactive random integer (parties 0..t) can deal a consistent sharing of a value outside
// [0, 2^bits), here 2^62 below its integer, so that r = low + 2^low high is no longer the
// integer its shared low bits say: with p = 2^127 - 1, r mod 2^low is one less, and every
// comparison of x is one of x - 1. Here each party inputs a_i = b_i (x = 0, not less): the
// honest parties get "less" for all of them, and no check of sharings could see it (the
// sharing is consistent). In malicious mode no such integer is dealt: the same cheat can only
// deal off the polynomial, which the check of the random sharings catches.
TEST(MaliciousEngine, AnOutOfRangeRandomIntegerIsWhyMasksComeFromBits) {
  const int n = 5;
  ClusterOptions::TestHooks hooks;
  hooks.cheat_party = 1;
  hooks.cheat.phase = CheatPhase::kBits;
  hooks.cheat.delta = uint64_t{1} << 62;
  const Body equal = [n](Engine& e) -> Result<std::vector<Fp>> {
    const int bits = 17, kappa = 40;
    std::vector<size_t> counts(n, 1);
    PA_ASSIGN_OR_RETURN(auto in, e.Input(counts, {kField.FromInt(5 + e.self())}));
    PA_ASSIGN_OR_RETURN(Preprocessed pre,
                        Preprocess(e, {MaskShape{static_cast<size_t>(n), bits - 1, kappa + 1}}, {},
                                   SquareOpening::kDirect));
    MaskPool pool(std::move(pre.masks[0]));
    Shares zero;
    for (int i = 0; i < n; ++i) zero.push_back(kField.Sub(in[i][0], in[i][0]));
    PA_ASSIGN_OR_RETURN(Shares less, LessThanZero(e, zero, bits, pool));
    return e.Open(less, "comparisons");
  };
  const std::vector<int64_t> right(n, 0);
  CheatRun honest = RunWith(n, Security::kSemiHonest, {}, equal, Relay::kAllToAll,
                            RandomnessMode::kInteractive);
  ASSERT_EQ(honest.outputs[0], right);
  CheatRun semi = RunWith(n, Security::kSemiHonest, {}, equal, Relay::kAllToAll,
                          RandomnessMode::kInteractive, hooks);
  ASSERT_EQ(semi.outcomes.size(), static_cast<size_t>(n));
  EXPECT_EQ(semi.outcomes[1].total_stats.test_cheats, 1u);
  const Verdict wrong = Judge(semi, 1, n, right);
  EXPECT_EQ(wrong.wrong, n - 1) << "semi-honest: " << wrong.example;
  EXPECT_EQ(semi.outputs[0], std::vector<int64_t>(n, 1));
  CheatRun mal = RunWith(n, Security::kMalicious, {}, equal, Relay::kAllToAll,
                         RandomnessMode::kInteractive, hooks);
  const Verdict caught = Judge(mal, 1, n, right);
  EXPECT_EQ(caught.wrong, 0);
  EXPECT_EQ(caught.detected, n - 1) << caught.example;
}

// The comparison protocol (masks from random bits, a masked opening, the carry tree) under
// randomised cheats, with both ways of opening the squares behind the bits.
TEST(MaliciousEngine, RandomisedCheatsInComparisonsAreNeverUndetected) {
  std::mt19937_64 gen(4242);
  for (SquareOpening squares : {SquareOpening::kReduced, SquareOpening::kDirect}) {
    int runs = 0, detected_runs = 0, semi_wrong_runs = 0;
    for (int n : {3, 5}) {
      CheatRun honest = RunCompare(n, Security::kMalicious, {}, squares);
      ASSERT_TRUE(honest.outcomes[0].status.ok()) << honest.outcomes[0].status.ToString();
      ASSERT_EQ(honest.outputs[0], ExpectedLess(n));
      // Preprocessing and the reveal; with reduced squares also the inputs, before the squares'
      // opening (the squares' own product round came after the inputs).
      EXPECT_EQ(honest.outcomes[0].total_stats.verifications,
                squares == SquareOpening::kReduced ? 3u : 2u);
      const uint64_t rounds = honest.outcomes[0].total_stats.rounds;
      for (int trial = 0; trial < 30; ++trial) {
        const int cheater = static_cast<int>(gen() % n);
        const uint64_t step = 2 + gen() % (rounds - 1);  // after set-up
        const bool everyone = step != kMaliciousInputStep && gen() % 2;
        const uint64_t to = everyone ? ~uint64_t{0} : uint64_t{1} << (gen() % n);
        std::vector<FaultPlan> faults(n);
        faults[cheater] = Cheat(step, to, gen() % 256, 1 + gen() % 1000003, everyone && gen() % 2);
        CheatRun run = RunCompare(n, Security::kMalicious, faults, squares);
        Verdict v = Judge(run, cheater, n, ExpectedLess(n));
        ++runs;
        EXPECT_EQ(v.wrong, 0) << "n " << n << " cheater " << cheater << " step " << step;
        EXPECT_EQ(v.other_abort, 0) << v.example;
        if (v.detected > 0) ++detected_runs;
        if (step < kMaliciousInputStep) continue;
        const std::vector<FaultPlan> semi_faults = SemiHonestTwin(faults, cheater);
        CheatRun semi = RunCompare(n, Security::kSemiHonest, semi_faults, squares);
        if (Judge(semi, cheater, n, ExpectedLess(n)).wrong > 0) ++semi_wrong_runs;
      }
    }
    EXPECT_GT(detected_runs, runs / 2);
    std::printf("comparisons (%s squares): %d cheats, %d detected, 0 undetected; semi-honest: "
                "%d delivered wrong comparisons\n",
                squares == SquareOpening::kDirect ? "direct" : "reduced", runs, detected_runs,
                semi_wrong_runs);
  }
}

}  // namespace
}  // namespace privauction
