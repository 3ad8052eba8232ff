// The secure auction, N parties in one process: every MPC result equals its plaintext reference
// (same assignment, same iteration count) and its total value equals an independent exact
// optimum (Hungarian on the padded matrix). Also: what is revealed, refusals, rectangular
// instances, fixed-iteration mode. Only counts are printed, never values.
#include "privauction/auction.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <mutex>
#include <random>

#include "exact_solver.h"
#include "privauction/auction_plain.h"
#include "privauction/local_cluster.h"

namespace privauction {
namespace {

using Values = std::vector<std::vector<int64_t>>;
using testing_exact::RectangularMax;

struct MpcRun {
  Status status;
  std::vector<std::optional<int>> tasks;  // per robot
  int iterations = 0;
  std::vector<std::vector<std::vector<int64_t>>> perturbations;
  std::vector<RevealRecord> reveals;       // party 0's log
  std::vector<std::vector<RevealRecord>> all_reveals;
};

int TightBits(const Values& v) {
  int64_t lo = 0, hi = 0;
  for (const auto& r : v) {
    for (int64_t x : r) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  }
  int ell = 2;
  while (!(lo >= -(int64_t{1} << (ell - 1)) && hi < (int64_t{1} << (ell - 1)))) ++ell;
  return ell;
}

MpcRun RunMpc(const Values& v, int helpers, AuctionParams params, uint64_t seed,
              Relay relay = Relay::kAllToAll,
              RandomnessMode randomness = RandomnessMode::kAuto,
              PrfKind prf = PrfKind::kAes128) {
  const int n = static_cast<int>(v.size());
  const int m = static_cast<int>(v[0].size());
  ClusterOptions o;
  o.engine.relay = relay;
  o.engine.randomness = randomness;
  o.engine.prf = prf;
  o.parties = n + helpers;
  o.seed = seed;
  o.engine.session = seed;
  o.engine.receive_timeout = std::chrono::milliseconds(60000);
  MpcRun run;
  run.tasks.resize(n);
  std::mutex mu;
  auto r = RunLocalCluster(Field::Mersenne127(), o, [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    const std::vector<int64_t> row = e.self() < n ? v[e.self()] : std::vector<int64_t>{};
    AuctionParams mine = params;
    if (e.self() == 0 && params.test_hooks.reveal_perturbation) {
      mine.test_hooks.noise_sink = [&](const std::vector<std::vector<int64_t>>& noise) {
        run.perturbations.push_back(noise);
      };
    }
    PA_ASSIGN_OR_RETURN(AuctionOutcome out, RunAuction(e, AuctionShape{n, m}, mine, row));
    std::lock_guard<std::mutex> lock(mu);
    if (e.self() < n) run.tasks[e.self()] = out.task;
    if (e.self() == 0) run.iterations = out.iterations;
    return Status::Ok();
  });
  if (!r.ok()) {
    run.status = r.status();
    return run;
  }
  for (const auto& out : *r) {
    if (!out.status.ok() && run.status.ok()) run.status = out.status;
    run.all_reveals.push_back(out.reveals);
  }
  run.reveals = (*r)[0].reveals;
  return run;
}

i128 TotalValue(const Values& v, const std::vector<std::optional<int>>& tasks) {
  i128 total = 0;
  std::vector<bool> used(v[0].size(), false);
  for (size_t i = 0; i < tasks.size(); ++i) {
    if (!tasks[i]) continue;
    EXPECT_FALSE(used[*tasks[i]]) << "task assigned twice";
    used[*tasks[i]] = true;
    total += v[i][*tasks[i]];
  }
  return total;
}

// narrow: only small value ranges (cheap comparisons), for the large shapes.
Values RandomInstance(std::mt19937_64& g, int n, int m, bool narrow = false) {
  Values v(n, std::vector<int64_t>(m));
  static const int kNarrow[] = {0, 2, 6};
  const int kind = narrow ? kNarrow[g() % 3] : static_cast<int>(g() % 8);
  auto uni = [&](int64_t lo, int64_t hi) {
    return lo + static_cast<int64_t>(g() % static_cast<uint64_t>(hi - lo + 1));
  };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      switch (kind) {
        case 0: v[i][j] = uni(-2, 2); break;                 // many ties
        case 1: v[i][j] = i == 0 ? uni(-50, 50) : v[0][j]; break;  // identical rows
        case 2: v[i][j] = 7; break;                           // all equal
        case 3: v[i][j] = uni(-100000, 100000); break;        // negative and wide
        case 6: v[i][j] = uni(-8, 8); break;
        case 4: v[i][j] = uni(0, 142); break;                 // ride-share-like range
        default: v[i][j] = uni(-1000, 1000); break;
      }
    }
  }
  return v;
}

int InstanceBudget(int normal) {
  // PRIVAUCTION_AUCTION_SCALE=0.1 runs a tenth of the instances (for quick local runs).
  if (const char* env = std::getenv("PRIVAUCTION_AUCTION_SCALE")) {
    return std::max(1, static_cast<int>(normal * std::atof(env)));
  }
#if defined(__SANITIZE_ADDRESS__)
  return std::max(1, normal / 10);
#else
  return normal;
#endif
}

// The most robots RandomShape draws: 10; 5 under the sanitizers; PRIVAUCTION_AUCTION_MAX_ROBOTS
// (2..10) where set (scripts/test-cross sets 5 under qemu, where one 10-robot auction takes
// minutes). A drawn n above it becomes it, and m follows from that n, so the mix of shapes
// below the cap is unchanged.
int MaxRobots() {
  if (const char* env = std::getenv("PRIVAUCTION_AUCTION_MAX_ROBOTS")) {
    return std::clamp(std::atoi(env), 2, 10);
  }
#if defined(__SANITIZE_ADDRESS__)
  return 5;
#else
  return 10;
#endif
}

// n = 2..10 robots (one helper where n = 2, sometimes one otherwise), m = 1..10 tasks. The
// cost of one in-process auction grows like N^2 M^3 per iteration, so most instances are small
// and only a few reach n = 8..10; n stays <= MaxRobots().
void RandomShape(std::mt19937_64& g, int index, int* n, int* m, int* helpers) {
  // Out of every 1000 instances: n = 10 once, 9 once, 8 twice, 7 three times, ...
  static const int kBounds[][2] = {{10, 1}, {9, 1}, {8, 2}, {7, 3}, {6, 8}, {5, 35},
                                   {4, 100}, {3, 350}, {2, 500}};
  int k = static_cast<int>((static_cast<int64_t>(index) * 7919) % 1000);  // a permutation
  *n = 2;
  for (const auto& b : kBounds) {
    if (k < b[1]) {
      *n = b[0];
      break;
    }
    k -= b[1];
  }
  *n = std::min(*n, MaxRobots());
  *m = std::max(1, std::min(10, *n + static_cast<int>(g() % 5) - 2));
  *helpers = *n == 2 ? 1 : static_cast<int>(g() % 4 == 0);
}

// Runs random instances `first` .. `first + count - 1` of one algorithm, each checked against
// its plaintext reference (assignment and iteration count) and the Hungarian optimum; at least
// `min_finished` of them must finish (paper may hit its cap, bertsekas never does). The
// instance index picks the shape and the parameters, so a range split into shards covers the
// same mix as one run.
void CheckRandomInstances(AuctionAlgorithm alg, MatchTest match, int first, int count,
                          uint64_t seed, int min_finished) {
  std::mt19937_64 g(seed + static_cast<uint64_t>(first));
  int checked = 0, capped = 0, with_reverse = 0, rectangular = 0;
  for (int k = first; k < first + count; ++k) {
    int n, m, h;
    RandomShape(g, k, &n, &m, &h);
    Values v = RandomInstance(g, n, m, /*narrow=*/n >= 6);
    AuctionParams p;
    p.algorithm = alg;
    p.match = match;
    p.sz_trials = 1 + 2 * (k % 2);       // k = 1 or 3
    p.sz_full_field = (k / 2) % 2 == 1;  // entries from [1, 2^b] or all of GF(p) \ {0}
    p.ell = TightBits(v);
    if (alg == AuctionAlgorithm::kBertsekas) {
      p.epsilon_scaled = BertsekasEpsilons(p, n, m);
      // Every fourth instance each: the plain forward auction, reverse after 1 (rectangular
      // shapes padded to square, so that reverse iterations meet dummy robots and tasks), 3
      // sweeps and reverse after 2; the rest the defaults (rectangular shapes: the rectangular
      // auction).
      if (k % 4 == 1) p.bertsekas = BertsekasTuning{false, 0, 0};
      if (k % 4 == 2) {
        p.bertsekas.reverse_after = 1;
        p.bertsekas.rectangular = 0;
      }
      if (k % 4 == 3) p.bertsekas = BertsekasTuning{false, 3, 2};
    } else {
      p.max_iterations = 25;
      p.test_hooks.reveal_perturbation = true;
    }
    // bertsekas: every fourth instance each of today's protocol, the tournament, the king relay
    // with direct squares, and all of them together.
    Relay relay = Relay::kAllToAll;
    if (alg == AuctionAlgorithm::kBertsekas) {
      const int variant = (k / 4) % 4;
      if (variant & 1) p.variants.argmax = ArgmaxMethod::kTournament;
      if (variant & 2) {
        relay = Relay::kKing;
        p.variants.squares = SquareOpening::kDirect;
      }
    }
    MpcRun run = RunMpc(v, h, p, seed + k, relay);
    Result<PlainAuctionResult> ref =
        alg == AuctionAlgorithm::kBertsekas
            ? PlainBertsekasWithSchedule(v, p.ell, p.epsilon_scaled, p.max_iterations,
                                         p.bertsekas)
            : PlainPaper(v, p.ell, run.perturbations, p.perturbation_bits, p.epsilon,
                         p.max_iterations);
    if (run.status.code() == StatusCode::kResourceExhausted) {
      // paper may hit its cap: then the reference must hit it too, never a wrong answer.
      ++capped;
      EXPECT_EQ(ref.status().code(), StatusCode::kResourceExhausted) << "instance " << k;
      continue;
    }
    ASSERT_TRUE(run.status.ok()) << "instance " << k << ": " << run.status.ToString();
    ASSERT_TRUE(ref.ok()) << "instance " << k << ": " << ref.status().ToString();
    EXPECT_EQ(run.iterations, ref->iterations) << "instance " << k;
    with_reverse += ref->reverse_iterations > 0;
    rectangular += alg == AuctionAlgorithm::kBertsekas &&
                   ResolveTuning(p.bertsekas, n, m).rectangular == 1;
    for (int i = 0; i < n; ++i) {
      EXPECT_EQ(run.tasks[i].value_or(-1), ref->assignment[i]) << "instance " << k << " robot " << i;
    }
    EXPECT_TRUE(TotalValue(v, run.tasks) == RectangularMax(v))
        << "instance " << k << " not optimal";
    ++checked;
  }
  std::printf("%d MPC auctions equal their reference and the optimum; %d hit the cap\n", checked,
              capped);
  if (alg == AuctionAlgorithm::kBertsekas) {
    std::printf("%d of them took reverse iterations, %d ran the rectangular auction\n",
                with_reverse, rectangular);
  }
  if (alg == AuctionAlgorithm::kBertsekas && checked >= 40) {
    EXPECT_GT(with_reverse, 0);
    EXPECT_GT(rectangular, 0);
  }
  // paper: the test says nothing if (nearly) every instance hits its cap of 25 iterations.
  EXPECT_GE(checked, min_finished) << capped << " of " << count << " hit the cap";
}

// 600 instances (0..599 of RandomShape's mix, so n = 10 once and n >= 6 nine times) in four
// shards of 150, so that ctest runs them beside each other. CI time bounds the count: 1200
// took 380 s of one core, most of the test stage.
class BertsekasShard : public ::testing::TestWithParam<int> {};

TEST_P(BertsekasShard, EqualsReferenceAndOptimum) {
  const int count = InstanceBudget(150);
  CheckRandomInstances(AuctionAlgorithm::kBertsekas, MatchTest::kExact, GetParam() * 150, count,
                       2026, count);
}

INSTANTIATE_TEST_SUITE_P(Auction, BertsekasShard, ::testing::Range(0, 4));

// paper, cap 25: on these wide-ranged random instances about 3/4 finish (measured: 292 and 283
// of 400 before the sanitizer scaling), so at least half must. 240 instances each (CI time).
TEST(Auction, PaperExactEqualsReferenceOrHitsCap) {
  const int count = InstanceBudget(240);
  CheckRandomInstances(AuctionAlgorithm::kPaper, MatchTest::kExact, 0, count, 31, count / 2);
}

TEST(Auction, PaperSchwartzZippelEqualsReferenceOrHitsCap) {
  const int count = InstanceBudget(240);
  CheckRandomInstances(AuctionAlgorithm::kPaper, MatchTest::kSchwartzZippel, 0, count, 4242,
                       count / 2);
}

// The 5 x 5 ride-share instance of issue 13 (robots and clients on the 0..100 grid, value =
// rounded distance), on which perturbed bids hit a cap of 400 for 5 of 8 seeds: with the
// paper's rule every seed finishes within 400 iterations, the run equals its plaintext
// reference iteration for iteration, and only one match bit per iteration and each robot's own
// task are revealed (besides the test-only noise).
TEST(Auction, PaperIssueInstanceFinishesForEverySeed) {
  const Values v = {{48, 74, 47, 30, 58}, {55, 81, 53, 36, 62}, {45, 67, 45, 28, 65},
                    {48, 30, 51, 57, 81}, {20, 41, 18, 30, 15}};
  // 9 seeds; 3 at scale 0.1 (the sanitizers, the package build); 1 below 0.07 (qemu).
  const int seeds = std::min(9, InstanceBudget(30));
  for (int seed = 1; seed <= seeds; ++seed) {
    AuctionParams p;
    p.algorithm = AuctionAlgorithm::kPaper;
    p.ell = TightBits(v);
    p.max_iterations = 400;
    p.test_hooks.reveal_perturbation = true;
    MpcRun run = RunMpc(v, 0, p, static_cast<uint64_t>(seed));
    ASSERT_TRUE(run.status.ok()) << "seed " << seed << ": " << run.status.ToString();
    auto ref = PlainPaper(v, p.ell, run.perturbations, p.perturbation_bits, p.epsilon,
                          p.max_iterations);
    ASSERT_TRUE(ref.ok()) << "seed " << seed << ": " << ref.status().ToString();
    EXPECT_EQ(run.iterations, ref->iterations) << "seed " << seed;
    for (int i = 0; i < 5; ++i) {
      EXPECT_EQ(run.tasks[i].value_or(-1), ref->assignment[i]) << "seed " << seed;
    }
    EXPECT_TRUE(TotalValue(v, run.tasks) == RectangularMax(v)) << "seed " << seed;
    for (const auto& log : run.all_reveals) {
      uint64_t match = 0, noise = 0;
      std::vector<uint64_t> to(5, 0);
      for (const RevealRecord& r : log) {
        if (r.label == "match") {
          EXPECT_EQ(r.to, -1);
          match += r.count;
        } else if (r.label == "perturbation (test only)") {
          noise += r.count;
        } else {
          ASSERT_EQ(r.label, "assignment");
          ASSERT_GE(r.to, 0);
          to[r.to] += r.count;
        }
      }
      EXPECT_EQ(match, static_cast<uint64_t>(run.iterations));
      EXPECT_EQ(noise, static_cast<uint64_t>(run.iterations) * 25);
      EXPECT_EQ(to, std::vector<uint64_t>(5, 1));
    }
    std::printf("issue 13 instance, seed %d: %d iterations\n", seed, run.iterations);
  }
}

// Reverse iterations on shares, on instances where the plaintext reference is known to take
// some (found by trying seeded random instances): the MPC run must make the same decisions,
// with and without start prices, and in fixed-iteration mode.
TEST(Auction, ReverseIterationsMatchReference) {
  std::mt19937_64 g(1234);
  int found = 0, tried = 0;
  while (found < InstanceBudget(8) && tried < 2000) {
    ++tried;
    const int n = 3 + static_cast<int>(g() % 3), m = 3 + static_cast<int>(g() % 4);
    Values v = RandomInstance(g, n, m, /*narrow=*/true);
    AuctionParams p;
    p.ell = TightBits(v);
    p.bertsekas.reverse_after = 1 + static_cast<int>(g() % 2);
    if (found % 2 == 1) p.bertsekas = BertsekasTuning{false, 0, p.bertsekas.reverse_after};
    auto ref = PlainBertsekas(v, p.ell, p.schedule, p.max_iterations, p.bertsekas);
    ASSERT_TRUE(ref.ok()) << ref.status().ToString();
    if (ref->reverse_iterations == 0) continue;
    ++found;
    MpcRun run = RunMpc(v, 0, p, 300 + found);
    ASSERT_TRUE(run.status.ok()) << run.status.ToString();
    EXPECT_EQ(run.iterations, ref->iterations) << "instance " << found;
    for (int i = 0; i < n; ++i) {
      EXPECT_EQ(run.tasks[i].value_or(-1), ref->assignment[i]) << "instance " << found;
    }
    EXPECT_TRUE(TotalValue(v, run.tasks) == RectangularMax(v));
    if (found == 1) {
      p.fixed_iterations = ref->iterations + 2;
      MpcRun fixed = RunMpc(v, 0, p, 301);
      ASSERT_TRUE(fixed.status.ok()) << fixed.status.ToString();
      EXPECT_EQ(fixed.tasks, run.tasks);
    }
  }
  EXPECT_EQ(found, InstanceBudget(8)) << "only " << found << " of " << tried
                                      << " instances took a reverse iteration";
}

// Every combination of relay, argmax method and square opening gives the reference's assignment
// and iteration count, and the very same reveal log on every party; with PRSS (variants 0 to 7)
// and with interactive randomness (8 to 15: seeded dealing, the king's double sharings dealt).
TEST(Auction, EveryVariantGivesTheReferenceAndTheSameRevealLog) {
  std::mt19937_64 g(4242);
  const int count = std::max(2, InstanceBudget(6));
  for (int k = 0; k < count; ++k) {
    const int n = 3 + static_cast<int>(g() % 4), m = 2 + static_cast<int>(g() % 5);  // odd M too
    Values v = RandomInstance(g, n, m, /*narrow=*/true);
    AuctionParams p;
    p.ell = TightBits(v);
    if (k % 3 == 1) p.bertsekas = BertsekasTuning{false, 0, 0};  // forward only, no sweeps
    if (k % 3 == 2) p.bertsekas.reverse_after = 1;
    auto ref = PlainBertsekas(v, p.ell, p.schedule, p.max_iterations, p.bertsekas);
    ASSERT_TRUE(ref.ok()) << ref.status().ToString();
    std::vector<RevealRecord> first_log;
    for (int variant = 0; variant < 16; ++variant) {
      AuctionParams q = p;
      q.variants.argmax = (variant & 1) ? ArgmaxMethod::kTournament : ArgmaxMethod::kAllPairs;
      q.variants.squares = (variant & 2) ? SquareOpening::kDirect : SquareOpening::kReduced;
      const Relay relay = (variant & 4) ? Relay::kKing : Relay::kAllToAll;
      const RandomnessMode randomness =
          variant >= 8 ? RandomnessMode::kInteractive : RandomnessMode::kAuto;
      MpcRun run = RunMpc(v, n == 3 ? 1 : 0, q, 500 + k, relay, randomness);
      ASSERT_TRUE(run.status.ok()) << "instance " << k << " variant " << variant << ": "
                                   << run.status.ToString();
      EXPECT_EQ(run.iterations, ref->iterations) << "instance " << k << " variant " << variant;
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(run.tasks[i].value_or(-1), ref->assignment[i])
            << "instance " << k << " variant " << variant << " robot " << i;
      }
      for (const auto& log : run.all_reveals) {
        ASSERT_EQ(log.size(), run.reveals.size());
        for (size_t r = 0; r < log.size(); ++r) {
          EXPECT_EQ(log[r].label, run.reveals[r].label);
          EXPECT_EQ(log[r].to, run.reveals[r].to);
          EXPECT_EQ(log[r].count, run.reveals[r].count);
        }
      }
      if (variant == 0) first_log = run.reveals;
      ASSERT_EQ(run.reveals.size(), first_log.size()) << "variant " << variant;
      for (size_t r = 0; r < first_log.size(); ++r) {
        EXPECT_EQ(run.reveals[r].label, first_log[r].label) << "variant " << variant;
        EXPECT_EQ(run.reveals[r].to, first_log[r].to) << "variant " << variant;
        EXPECT_EQ(run.reveals[r].count, first_log[r].count) << "variant " << variant;
      }
    }
  }
}

// Either PRF (random.h, PrfKind) under every source of randomness: PRSS, seeded interactive
// sharings, zero sharings of both relays. N = 3..5, each against the plaintext reference and
// the exact optimum.
TEST(Auction, BothPrfsGiveTheReference) {
  std::mt19937_64 g(777);
  for (int k = 0; k < 3; ++k) {
    const int n = 3 + k, m = 3 + static_cast<int>(g() % 3);
    Values v = RandomInstance(g, n, m, /*narrow=*/true);
    AuctionParams p;
    p.ell = TightBits(v);
    auto ref = PlainBertsekas(v, p.ell, p.schedule, p.max_iterations, p.bertsekas);
    ASSERT_TRUE(ref.ok()) << ref.status().ToString();
    for (PrfKind prf : {PrfKind::kAes128, PrfKind::kChaCha20}) {
      for (int variant = 0; variant < 2; ++variant) {
        const Relay relay = variant == 0 ? Relay::kAllToAll : Relay::kKing;
        const RandomnessMode randomness =
            variant == 0 ? RandomnessMode::kAuto : RandomnessMode::kInteractive;
        MpcRun run = RunMpc(v, 0, p, 900 + k, relay, randomness, prf);
        const std::string what = std::string(PrfKindName(prf)) + " n=" + std::to_string(n) +
                                 " variant " + std::to_string(variant);
        ASSERT_TRUE(run.status.ok()) << what << ": " << run.status.ToString();
        EXPECT_EQ(run.iterations, ref->iterations) << what;
        for (int i = 0; i < n; ++i) {
          EXPECT_EQ(run.tasks[i].value_or(-1), ref->assignment[i]) << what << " robot " << i;
        }
        EXPECT_TRUE(TotalValue(v, run.tasks) == RectangularMax(v)) << what;
      }
    }
  }
}

TEST(Auction, RevealsOnlyDoneBitsAndOwnAssignments) {
  Values v = {{5, 1, 3, 0}, {5, 1, 3, 0}, {2, 8, 1, 4}};  // identical rows 0 and 1
  for (int fixed : {0, 40}) {
    AuctionParams p;
    p.ell = 5;
    p.fixed_iterations = fixed;
    MpcRun run = RunMpc(v, 1, p, 9);
    ASSERT_TRUE(run.status.ok()) << run.status.ToString();
    for (const auto& log : run.all_reveals) {
      uint64_t done = 0, finished = 0;
      std::vector<uint64_t> to(4, 0);
      for (const RevealRecord& r : log) {
        if (r.label == "done") {
          EXPECT_EQ(r.to, -1);
          done += r.count;
        } else if (r.label == "finished") {
          EXPECT_EQ(r.to, -1);
          finished += r.count;
        } else {
          ASSERT_EQ(r.label, "assignment");
          ASSERT_GE(r.to, 0);
          to[r.to] += r.count;
        }
      }
      if (fixed == 0) {
        EXPECT_EQ(done, static_cast<uint64_t>(run.iterations));
        EXPECT_EQ(finished, 0u);
      } else {
        EXPECT_EQ(done, 0u);  // not even the iteration count leaks
        EXPECT_EQ(finished, 1u);
        EXPECT_EQ(run.iterations, fixed);
      }
      EXPECT_EQ(to, (std::vector<uint64_t>{1, 1, 1, 0}));  // one to each robot, none to the helper
    }
    EXPECT_TRUE(TotalValue(v, run.tasks) == RectangularMax(v));
  }
}

TEST(Auction, FixedIterationsMatchesNormalRun) {
  std::mt19937_64 g(77);
  for (int k = 0; k < InstanceBudget(16); ++k) {
    int n, m, h;
    RandomShape(g, 1000 + k * 37, &n, &m, &h);
    n = std::min(n, 5);
    m = std::min(m, 5);
    Values v = RandomInstance(g, n, m);
    AuctionParams p;
    p.ell = TightBits(v);
    if (k % 2 == 1) p.bertsekas.reverse_after = 1;  // reverse iterations (and the frozen
                                                     // direction) inside the fixed run
    MpcRun normal = RunMpc(v, n == 2 ? 1 : h, p, 5 + k);
    ASSERT_TRUE(normal.status.ok()) << normal.status.ToString();
    p.fixed_iterations = normal.iterations + 3;
    MpcRun fixed = RunMpc(v, n == 2 ? 1 : h, p, 5 + k);
    ASSERT_TRUE(fixed.status.ok()) << fixed.status.ToString();
    EXPECT_EQ(fixed.tasks, normal.tasks) << "instance " << k;
    p.fixed_iterations = std::max(1, normal.iterations - 1);
    if (normal.iterations > 1) {
      MpcRun short_run = RunMpc(v, n == 2 ? 1 : h, p, 5 + k);
      EXPECT_EQ(short_run.status.code(), StatusCode::kResourceExhausted);
    }
  }
}

TEST(Auction, RectangularInstancesGiveNoTaskToExtraRobots) {
  Values more_robots = {{9, 1}, {8, 2}, {7, 3}, {1, 1}};  // 4 robots, 2 tasks
  AuctionParams p;
  p.ell = 5;
  MpcRun run = RunMpc(more_robots, 0, p, 3);
  ASSERT_TRUE(run.status.ok()) << run.status.ToString();
  int with_task = 0;
  for (const auto& t : run.tasks) with_task += t.has_value();
  EXPECT_EQ(with_task, 2);
  EXPECT_TRUE(TotalValue(more_robots, run.tasks) == RectangularMax(more_robots));
  Values more_tasks = {{1, 5, 2, 9, 3}, {4, 4, 8, 1, 0}, {2, 9, 2, 2, 2}};
  run = RunMpc(more_tasks, 0, p, 4);
  ASSERT_TRUE(run.status.ok()) << run.status.ToString();
  for (const auto& t : run.tasks) EXPECT_TRUE(t.has_value());
  EXPECT_TRUE(TotalValue(more_tasks, run.tasks) == RectangularMax(more_tasks));
}

// A price war on shares: past the quick phase, the scaled phases and the reverse clean-up give
// the reference's assignment and iteration count, with every argmax method and relay, for more
// tasks than robots and (transposed) more robots than tasks; the one-phase fixed-iteration mode
// gives the same optimum.
TEST(Auction, RectangularPriceWarTakesTheScaledPath) {
  // Under qemu (scripts/test-cross sets PRIVAUCTION_AUCTION_SCALE below 1) this test took 460 s
  // on armhf: there it runs one variant per relay and argmax (all-pairs all-to-all, tournament
  // king) for the wide instance and the second alone for the tall one, and not the
  // fixed-iteration mode (natively it runs everything).
  // The same under the sanitizers (105 s there in full).
  [[maybe_unused]] const char* scale = std::getenv("PRIVAUCTION_AUCTION_SCALE");
#ifdef PRIVAUCTION_SANITIZE_BUILD
  const bool reduced = true;
#else
  const bool reduced = scale != nullptr && std::atof(scale) < 1;
#endif
  const Values wide = {{900, 900, 3, 0}, {900, 900, 5, 0}, {900, 900, 2, 1}};
  Values tall(4, std::vector<int64_t>(3));
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 3; ++j) tall[i][j] = wide[j][i];
  }
  for (const Values& v : {wide, tall}) {
    const int n = static_cast<int>(v.size());
    AuctionParams p;
    p.ell = 11;
    auto ref = PlainBertsekas(v, p.ell, p.schedule, p.max_iterations, p.bertsekas);
    ASSERT_TRUE(ref.ok()) << ref.status().ToString();
    ASSERT_GT(ref->phase_iterations.size(), 1u);  // past the quick phase
    ASSERT_GE(ref->reverse_iterations, 1);
    for (int variant = 0; variant < 4; ++variant) {
      if (reduced && variant != 3 && (n == 4 || variant != 0)) continue;
      AuctionParams q = p;
      q.variants.argmax = (variant & 1) ? ArgmaxMethod::kTournament : ArgmaxMethod::kAllPairs;
      const Relay relay = (variant & 2) ? Relay::kKing : Relay::kAllToAll;
      MpcRun run = RunMpc(v, n == 3 ? 1 : 0, q, 700 + variant, relay);
      ASSERT_TRUE(run.status.ok()) << "variant " << variant << ": " << run.status.ToString();
      EXPECT_EQ(run.iterations, ref->iterations) << "variant " << variant;
      for (int i = 0; i < n; ++i) {
        EXPECT_EQ(run.tasks[i].value_or(-1), ref->assignment[i]) << "variant " << variant;
      }
      EXPECT_TRUE(TotalValue(v, run.tasks) == RectangularMax(v));
      uint64_t done = 0;
      for (const RevealRecord& r : run.reveals) done += r.label == "done" ? r.count : 0;
      EXPECT_EQ(done, static_cast<uint64_t>(ref->iterations));  // one done bit per iteration
    }
    if (reduced) continue;  // the fixed-iteration run is most of the time (hundreds of iterations)
    auto one = PlainRectangularOnePhase(v, p.ell, 100000);
    ASSERT_TRUE(one.ok());
    p.fixed_iterations = one->iterations;
    MpcRun fixed = RunMpc(v, n == 3 ? 1 : 0, p, 710);
    ASSERT_TRUE(fixed.status.ok()) << fixed.status.ToString();
    EXPECT_TRUE(TotalValue(v, fixed.tasks) == RectangularMax(v));
  }
}

TEST(Auction, Refusals) {
  AuctionParams p;
  p.ell = 8;
  // Two robots and no helper: t = 0 is refused before anything runs.
  MpcRun two = RunMpc({{1, 2}, {3, 4}}, 0, p, 1);
  EXPECT_EQ(two.status.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(two.status.message().find("helper"), std::string::npos) << two.status.message();
  // A value outside the 8-bit range.
  MpcRun big = RunMpc({{1, 2}, {300, 4}, {0, 0}}, 0, p, 1);
  EXPECT_FALSE(big.status.ok());
  EXPECT_EQ(big.status.message().find("300"), std::string::npos) << "a value leaked into an error";
  // Field too small for the requested bit length and statistical security.
  p.ell = 62;
  p.kappa = 60;
  MpcRun wide = RunMpc({{1, 2}, {3, 4}, {0, 0}}, 0, p, 1);
  EXPECT_EQ(wide.status.code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace privauction
