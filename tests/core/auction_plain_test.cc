// The plaintext auction references against an independent exact solver.
//
// The solver written here (a Hungarian algorithm on the padded square matrix, checked against
// brute force over all permutations for M <= 7) shares no code with the auction. Instances come
// from the tools/ generators (compiled into this binary: the test links privauction_core only)
// and from local generators for ties, identical rows, all-equal matrices and extreme values.
// Only counts are printed, never values.

#include "privauction/auction_plain.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <initializer_list>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "privauction/field.h"
#include "exact_solver.h"

// The instance generators live in tools/ (linked into the simulator library); compile them in.
#include "../../tools/instances.cc"  // NOLINT(bugprone-suspicious-include)
#include "../../tools/instances.h"

namespace privauction {
namespace {

using Matrix = std::vector<std::vector<int64_t>>;
using Perturbations = std::vector<Matrix>;

// 100 shapes (n, m = 1..10) x 30: 3000 instances, about 1.5 s (about 7 s under ASan).
constexpr int kInstancesPerShape = 30;
constexpr int kPaperEvery = 1;  // paper on every kPaperEvery-th instance
constexpr int kBertsekasCap = 1'000'000;
constexpr int kPaperCap = 500;  // capped paper runs dominate the run time

// ---------------------------------------------------------------------------------------------
// Independent exact solvers (maximum-weight perfect matching of a square matrix).

using testing_exact::BruteForceMax;
using testing_exact::HungarianMax;
using testing_exact::PadWithZeros;

// Checks that `assignment` is a valid matching of the n x m instance (distinct real tasks, -1
// otherwise, every real task assigned when n >= m, every robot assigned when n <= m) and returns
// its value on the padded matrix.
i128 CheckedValue(const Matrix& values, const std::vector<int>& assignment, std::string* error) {
  const int n = static_cast<int>(values.size());
  const int m = static_cast<int>(values[0].size());
  if (static_cast<int>(assignment.size()) != n) {
    *error = "assignment has the wrong size";
    return 0;
  }
  std::vector<bool> taken(m, false);
  int assigned = 0;
  i128 total = 0;
  for (int i = 0; i < n; ++i) {
    const int j = assignment[i];
    if (j == -1) continue;
    if (j < 0 || j >= m) {
      *error = "robot " + std::to_string(i) + " has an invalid task index";
      return 0;
    }
    if (taken[j]) {
      *error = "task " + std::to_string(j) + " assigned twice";
      return 0;
    }
    taken[j] = true;
    ++assigned;
    total += values[i][j];
  }
  if (assigned != std::min(n, m)) {
    *error = std::to_string(assigned) + " robots assigned, expected " +
             std::to_string(std::min(n, m));
  }
  return total;
}

std::string I128ToString(i128 x) {  // for failure messages of synthetic test data only
  if (x == 0) return "0";
  const bool neg = x < 0;
  std::string s;
  while (x != 0) {
    const int d = static_cast<int>(x % 10);
    s.push_back(static_cast<char>('0' + (d < 0 ? -d : d)));
    x /= 10;
  }
  if (neg) s.push_back('-');
  std::reverse(s.begin(), s.end());
  return s;
}

// ---------------------------------------------------------------------------------------------
// Instance kinds.

enum Kind {
  kTiny,          // uniform in [0, 3]: many ties
  kSignedSmall,   // uniform in [-4, 4]
  kBinary,        // {0, 1}
  kWide,          // uniform in [-10^6, 10^6]
  kRideShare,     // tools/instances.h
  kUniform1e5,    // tools/instances.h, [0, 1e5]
  kIdenticalRows, // every row the same
  kAllEqual,      // every entry the same (possibly negative or extreme)
  kExtreme,       // within 3 of the ell_in bounds, ell_in random in [2, 62]
  kNumKinds
};

const char* KindName(int k) {
  static const char* kNames[] = {"tiny[0,3]", "signed[-4,4]", "binary", "wide[-1e6,1e6]",
                                 "ride-share", "uniform[0,1e5]", "identical-rows", "all-equal",
                                 "extreme"};
  return kNames[k];
}

struct Instance {
  Matrix values;
  int ell_in = 32;
  int kind = 0;
};

int64_t Draw(std::mt19937_64& g, int64_t lo, int64_t hi) {
  return std::uniform_int_distribution<int64_t>(lo, hi)(g);
}

Instance MakeInstance(int kind, int n, int m, std::mt19937_64& g) {
  Instance in;
  in.kind = kind;
  Matrix& v = in.values;
  v.assign(n, std::vector<int64_t>(m, 0));
  auto fill = [&](int64_t lo, int64_t hi) {
    for (auto& row : v)
      for (auto& x : row) x = Draw(g, lo, hi);
  };
  switch (kind) {
    case kTiny: fill(0, 3); break;
    case kSignedSmall: fill(-4, 4); break;
    case kBinary: fill(0, 1); break;
    case kWide: fill(-1'000'000, 1'000'000); break;
    case kRideShare: v = sim::RideShareInstance(n, m, g()); break;
    case kUniform1e5: v = sim::UniformInstance(n, m, 0, 100000, g()); break;
    case kIdenticalRows: {
      std::vector<int64_t> row(m);
      for (auto& x : row) x = Draw(g, -50, 50);
      for (auto& r : v) r = row;
      break;
    }
    case kAllEqual: {
      const int64_t c = Draw(g, 0, 3) == 0 ? -(int64_t{1} << 40) : Draw(g, -20, 20);
      for (auto& r : v) std::fill(r.begin(), r.end(), c);
      break;
    }
    case kExtreme: {
      in.ell_in = static_cast<int>(Draw(g, 2, 62));
      const int64_t hi = int64_t{1} << (in.ell_in - 1);
      for (auto& row : v)
        for (auto& x : row) {
          const int64_t off = Draw(g, 0, std::min<int64_t>(2, hi - 1));
          x = Draw(g, 0, 1) ? hi - 1 - off : -hi + off;
        }
      return in;
    }
    default: break;
  }
  // Either the tight bit length of the values or the daemon's default 32 (or 62 now and then).
  const int tight = sim::BitsForValues(v);
  const int64_t r = Draw(g, 0, 9);
  in.ell_in = r < 6 ? tight : (r < 9 ? std::max(tight, 32) : 62);
  return in;
}

// The paper auction with fresh noise from PerturbationsFromSeed(M, r, ., seed): starts with a
// few matrices and regrows (prefix-stable) on "not enough perturbations", so that capped runs do
// not cost cap * M^2 draws up front. Never more than `cap` matrices: with exactly `cap` the cap
// error comes first.
Result<PlainAuctionResult> PaperFresh(const Matrix& values, int ell_in, int r, int64_t eps,
                                      int cap, uint64_t seed) {
  const int M = static_cast<int>(std::max(values.size(), values[0].size()));
  int count = std::min(cap, 64);
  while (true) {
    auto res = PlainPaper(values, ell_in, PerturbationsFromSeed(M, r, count, seed), r, eps, cap);
    if (res.ok() || res.status().message() != "not enough perturbations") return res;
    EXPECT_LT(count, cap);  // with cap matrices the cap is reached first
    if (count >= cap) return res;
    count = std::min(cap, count * 8);
  }
}

// One matrix for every iteration (the old fixed-perturbation protocol).
Perturbations Repeat(const Matrix& rho, int count) {
  return Perturbations(static_cast<size_t>(count), rho);
}

// ---------------------------------------------------------------------------------------------

TEST(ReferenceSolverTest, HungarianMatchesBruteForce) {
  std::mt19937_64 g(7);
  int checked = 0;
  for (int M = 1; M <= 7; ++M) {
    for (int t = 0; t < 60; ++t) {
      Matrix a(M, std::vector<int64_t>(M));
      const int64_t range = t % 3 == 0 ? 2 : (t % 3 == 1 ? 100 : (int64_t{1} << 61) - 1);
      for (auto& row : a)
        for (auto& x : row) x = Draw(g, -range, range);
      std::vector<int> r2c;
      const i128 h = HungarianMax(a, &r2c);
      ASSERT_EQ(I128ToString(h), I128ToString(BruteForceMax(a))) << "M=" << M << " t=" << t;
      // The returned permutation achieves the optimum.
      i128 s = 0;
      std::vector<bool> used(M, false);
      for (int i = 0; i < M; ++i) {
        ASSERT_FALSE(used[r2c[i]]);
        used[r2c[i]] = true;
        s += a[i][r2c[i]];
      }
      ASSERT_EQ(I128ToString(s), I128ToString(h));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 7 * 60);
}

// Tuning variants checked by the property tests: the default (auto by shape), the plain forward
// auction, and two that switch to reverse iterations much sooner (reverse_after 1 and 2, more
// sweeps).
std::vector<BertsekasTuning> TuningVariants() {
  BertsekasTuning plain;
  plain.mean_start = false;
  plain.start_sweeps = 0;
  plain.reverse_after = 0;
  BertsekasTuning eager;
  eager.reverse_after = 1;
  BertsekasTuning sweepy;
  sweepy.mean_start = false;
  sweepy.start_sweeps = 3;
  sweepy.reverse_after = 2;
  // Rectangular shapes padded to M x M (the default there is the rectangular auction).
  BertsekasTuning padded;
  padded.rectangular = 0;
  return {BertsekasTuning{}, plain, eager, sweepy, padded};
}

// The main property test: bertsekas (every tuning variant) is always optimal; paper (fresh
// noise every iteration) is optimal or hits the cap, never a wrong answer.
// The rectangular auction's phases: the quick phase alone (at most kRectangularQuickIterations,
// no clean-up) or the quick phase, the scaled phases and the clean-up (*scaled counts those);
// the one-phase variant reaches the same optimum, in the same iterations when the quick phase
// sufficed.
void CheckRectangularPhases(const Matrix& values, int ell_in, i128 opt,
                            const PlainAuctionResult& res, int* scaled) {
  const int R = static_cast<int>(std::min(values.size(), values[0].size()));
  const size_t phases = res.phase_iterations.size();
  ASSERT_TRUE(phases == 1 || phases == RectangularSchedule(ell_in, R).size() + 2);
  if (phases == 1) {
    ASSERT_LE(res.iterations, kRectangularQuickIterations);
    ASSERT_EQ(res.reverse_iterations, 0);
  } else {
    ASSERT_EQ(res.phase_iterations[0], kRectangularQuickIterations);
    ASSERT_EQ(res.reverse_iterations, res.phase_iterations.back());
    ++*scaled;
  }
  auto one = PlainRectangularOnePhase(values, ell_in, kBertsekasCap);
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  std::string err;
  ASSERT_EQ(I128ToString(CheckedValue(values, one->assignment, &err)), I128ToString(opt));
  if (phases == 1) {
    ASSERT_EQ(one->iterations, res.iterations);
  }
}

// One run of the paper auction with fresh noise: optimal, or (*capped) the iteration cap.
void CheckPaperRun(const Matrix& values, int ell_in, i128 opt, uint64_t seed, bool* capped) {
  auto rp = PaperFresh(values, ell_in, 8, 1, kPaperCap, seed);
  *capped = !rp.ok();
  if (!rp.ok()) {
    ASSERT_EQ(rp.status().code(), StatusCode::kResourceExhausted) << rp.status().ToString();
    ASSERT_EQ(rp.status().message(), "iteration cap of " + std::to_string(kPaperCap) + " reached");
    return;
  }
  std::string err;
  ASSERT_EQ(I128ToString(CheckedValue(values, rp->assignment, &err)), I128ToString(opt));
  ASSERT_EQ(err, "");
  ASSERT_GE(rp->iterations, 1);
  ASSERT_LE(rp->iterations, kPaperCap);
}

// The phases of a bertsekas run: the rectangular auction (n != m unless padding is asked for or
// the shape is near-square) as CheckRectangularPhases checks it, else one phase per entry of
// EpsilonSchedule; every phase at least one iteration, and PlainBertsekas is
// PlainBertsekasWithSchedule over EpsilonSchedule. *rectangular: which auction ran.
void CheckBertsekasPhases(const Matrix& values, int ell_in, i128 opt,
                          const EpsilonScheduleParams& schedule, const BertsekasTuning& tuning,
                          const PlainAuctionResult& res, bool* rectangular, int* scaled) {
  const int n = static_cast<int>(values.size()), m = static_cast<int>(values[0].size());
  const BertsekasTuning resolved = ResolveTuning(tuning, n, m);
  const auto eps_list = EpsilonSchedule(std::max(n, m), ell_in, schedule,
                                        resolved.reverse_after == 0);
  *rectangular = resolved.rectangular == 1;
  const bool auto_rect = tuning.rectangular == BertsekasTuning::kAuto;
  ASSERT_EQ(*rectangular,
            n != m && tuning.rectangular != 0 && !(auto_rect && NearSquareShape(n, m)));
  if (*rectangular) {
    CheckRectangularPhases(values, ell_in, opt, res, scaled);
    if (testing::Test::HasFatalFailure()) return;
  } else {
    ASSERT_EQ(res.phase_iterations.size(), eps_list.size());
  }
  int sum = 0;
  for (const int k : res.phase_iterations) {
    ASSERT_GE(k, 1);  // every phase starts with everyone unassigned
    sum += k;
  }
  ASSERT_EQ(sum, res.iterations);
  auto same = PlainBertsekasWithSchedule(values, ell_in, eps_list, kBertsekasCap, tuning);
  ASSERT_TRUE(same.ok());
  ASSERT_EQ(same->assignment, res.assignment);
  ASSERT_EQ(same->phase_iterations, res.phase_iterations);
}

TEST(PlainAuctionTest, RandomInstancesAgainstHungarian) {
  std::mt19937_64 g(20240611);
  const EpsilonScheduleParams schedule;  // the defaults
  const std::vector<BertsekasTuning> variants = TuningVariants();
  int bertsekas_checked = 0, brute_checked = 0, eps1_checked = 0;
  std::vector<long long> variant_iterations(variants.size(), 0);
  std::vector<long long> variant_reverse(variants.size(), 0);
  int paper_runs[kNumKinds] = {}, paper_capped[kNumKinds] = {}, paper_optimal[kNumKinds] = {};
  int kind_count[kNumKinds] = {};
  int square_runs = 0, square_capped = 0, rectangular_scaled = 0;
  for (int n = 1; n <= 10; ++n) {
    for (int m = 1; m <= 10; ++m) {
      for (int t = 0; t < kInstancesPerShape; ++t) {
        const int kind = static_cast<int>((t + n * 3 + m * 7) % kNumKinds);
        const Instance in = MakeInstance(kind, n, m, g);
        ++kind_count[kind];
        const Matrix padded = PadWithZeros(in.values);
        const int M = static_cast<int>(padded.size());
        std::vector<int> r2c;
        const i128 opt = HungarianMax(padded, &r2c);
        if (M <= 7) {
          ASSERT_EQ(I128ToString(opt), I128ToString(BruteForceMax(padded)));
          ++brute_checked;
        }
        SCOPED_TRACE("n=" + std::to_string(n) + " m=" + std::to_string(m) + " t=" +
                     std::to_string(t) + " kind=" + KindName(kind) +
                     " ell_in=" + std::to_string(in.ell_in));

        std::string err;
        for (size_t v = 0; v < variants.size(); ++v) {
          const BertsekasTuning& tuning = variants[v];
          auto res = PlainBertsekas(in.values, in.ell_in, schedule, kBertsekasCap, tuning);
          ASSERT_TRUE(res.ok()) << "variant " << v << ": " << res.status().ToString();
          const i128 got = CheckedValue(in.values, res->assignment, &err);
          ASSERT_EQ(err, "") << "variant " << v;
          ASSERT_EQ(I128ToString(got), I128ToString(opt)) << "variant " << v;
          bool rectangular = false;
          CheckBertsekasPhases(in.values, in.ell_in, opt, schedule, tuning, *res, &rectangular,
                               &rectangular_scaled);
          if (testing::Test::HasFatalFailure()) return;
          variant_iterations[v] += res->iterations;
          variant_reverse[v] += res->reverse_iterations;
          if (tuning.reverse_after == 0 && !rectangular) {
            ASSERT_EQ(res->reverse_iterations, 0);
          }
        }
        ++bertsekas_checked;

        // Plain eps = 1 (no scaling) where the value spread is small enough to be quick.
        if (kind != kWide && kind != kUniform1e5 && kind != kExtreme &&
            !(kind == kAllEqual && in.values[0][0] < -1000)) {
          auto r1 = PlainBertsekasWithSchedule(in.values, in.ell_in, {1}, kBertsekasCap,
                                               variants[t % variants.size()]);
          ASSERT_TRUE(r1.ok()) << r1.status().ToString();
          // (The rectangular auction has its own schedule and ignores the list.)
          if (n == m || variants[t % variants.size()].rectangular == 0) {
            ASSERT_EQ(r1->phase_iterations.size(), 1u);
          }
          ASSERT_EQ(I128ToString(CheckedValue(in.values, r1->assignment, &err)),
                    I128ToString(opt));
          ASSERT_EQ(err, "");
          ++eps1_checked;
        }

        if (t % kPaperEvery == 0) {
          bool capped = false;
          CheckPaperRun(in.values, in.ell_in, opt, g(), &capped);
          if (testing::Test::HasFatalFailure()) return;
          ++paper_runs[kind];
          ++(capped ? paper_capped : paper_optimal)[kind];
          if (n == m) {
            ++square_runs;
            square_capped += capped;
          }
        }
      }
    }
  }
  EXPECT_GE(bertsekas_checked, 2000);
  // The scaled phases and the clean-up are exercised (and checked optimal above).
  EXPECT_GT(rectangular_scaled, 50);
  std::printf("rectangular runs past the quick phase: %d\n", rectangular_scaled);
  std::printf("bertsekas: %d instances optimal (%d also brute-forced, %d also with eps = 1)\n",
              bertsekas_checked, brute_checked, eps1_checked);
  std::printf("bertsekas iterations in total: default %lld, plain forward %lld, reverse_after 1 "
              "%lld, 3 sweeps + reverse_after 2 %lld, padded %lld\n",
              variant_iterations[0], variant_iterations[1], variant_iterations[2],
              variant_iterations[3], variant_iterations[4]);
  std::printf("bertsekas reverse iterations: %lld, %lld, %lld, %lld\n", variant_reverse[0],
              variant_reverse[1], variant_reverse[2], variant_reverse[3]);
  // The reverse half is exercised (and checked optimal above) by every variant that has it.
  EXPECT_GT(variant_reverse[0], 0);
  EXPECT_GT(variant_reverse[2], 1000);
  EXPECT_GT(variant_reverse[3], 1000);
  for (int k = 0; k < kNumKinds; ++k) {
    EXPECT_GT(kind_count[k], 100) << KindName(k);
    std::printf("paper, %-15s: %4d runs, %4d optimal, %4d hit the cap of %d\n", KindName(k),
                paper_runs[k], paper_optimal[k], paper_capped[k], kPaperCap);
    EXPECT_EQ(paper_runs[k], paper_optimal[k] + paper_capped[k]);
  }
  std::printf("paper, square instances only: %d runs, %d hit the cap\n", square_runs,
              square_capped);
}

BertsekasTuning PlainForward() {
  BertsekasTuning t;
  t.mean_start = false;
  t.start_sweeps = 0;
  t.reverse_after = 0;
  return t;
}

TEST(PlainAuctionTest, BertsekasHandWorkedExample) {
  // [[1,1],[1,1]], the plain forward auction, schedule {1}: M = 2, V = v * M (M+1) = 6
  // everywhere, eps = 1 * M = 2. It 1: both bid p0 + 0 + 2 = 2 on task 0 (lowest index), robot
  // 0 wins. It 2: robot 1 sees u = (4, 6), bids 6 - 4 + 2 = 4 on task 1. Done after 2.
  auto r = PlainBertsekasWithSchedule({{1, 1}, {1, 1}}, 8, {1}, 100, PlainForward());
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->assignment, (std::vector<int>{0, 1}));
  EXPECT_EQ(r->iterations, 2);
  EXPECT_EQ(r->phase_iterations, (std::vector<int>{2}));

  // Equal bids on one task: the lowest robot index wins. Robots 0 and 1 both want task 0 with
  // the same bid; robot 2 wants task 1.
  auto r2 = PlainBertsekasWithSchedule({{5, 0, 0}, {5, 0, 0}, {0, 5, 0}}, 8, {1}, 100,
                                       PlainForward());
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->assignment[0], 0);
  EXPECT_EQ(r2->assignment[2], 1);
  EXPECT_EQ(r2->assignment[1], 2);

  // M = 1: w2 = w1, bid = eps; one iteration per phase, whatever the tuning.
  for (const BertsekasTuning& t : TuningVariants()) {
    const size_t phases =
        EpsilonSchedule(1, 12, {}, ResolveTuning(t, 1, 1).reverse_after == 0).size();
    ASSERT_GE(phases, 2u);
    auto r3 = PlainBertsekas({{-7}}, 12, {}, 100, t);
    ASSERT_TRUE(r3.ok()) << r3.status().ToString();
    EXPECT_EQ(r3->assignment, (std::vector<int>{0}));
    EXPECT_EQ(r3->iterations, static_cast<int>(phases));
  }
}

TEST(PlainAuctionTest, BertsekasReverseIterationHandWorked) {
  // v = [[1,0,2],[3,1,0],[3,0,2]], no start prices, reverse after 1 forward iteration without a
  // new assignment, schedule {1}: M = 3, V = 12 v, eps = 3.
  // It 1 (forward): robot 0 bids 24 - 12 + 3 = 15 on task 2, robot 1 36 - 12 + 3 = 27 and robot
  //   2 36 - 24 + 3 = 15 on task 0; robot 1 takes task 0, robot 0 task 2. p = (27, 0, 15),
  //   profits: winners w2 - eps = (9, 9), the loser robot 2 its best utility 36. Progress.
  // It 2 (forward): robot 2 sees u = (9, 0, 9), bids 36 - 9 + 3 = 30 on task 0 (lowest index)
  //   and displaces robot 1; its profit 9 - 3 = 6. Still 2 assigned: switch to reverse.
  // It 3 (reverse): the unowned task 1 sees V[.][1] - pi = (-9, 3, -6), offers robot 1 the profit
  //   12 - (-6) + 3 = 21 at the price -6 - 3 = -9; robot 1 takes it. Everyone is assigned.
  BertsekasTuning t = PlainForward();
  t.reverse_after = 1;
  const Matrix v = {{1, 0, 2}, {3, 1, 0}, {3, 0, 2}};
  auto r = PlainBertsekasWithSchedule(v, 3, {1}, 100, t);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->assignment, (std::vector<int>{2, 1, 0}));  // value 6, the optimum
  EXPECT_EQ(r->iterations, 3);
  EXPECT_EQ(r->reverse_iterations, 1);
  // Forward only, robot 1 bids for task 1 itself in iteration 3: same assignment, same count.
  auto f = PlainBertsekasWithSchedule(v, 3, {1}, 100, PlainForward());
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->assignment, (std::vector<int>{2, 1, 0}));
  EXPECT_EQ(f->iterations, 3);
}

// Large jumps in epsilon and non-monotone lists, under every tuning: still exactly optimal.
// Small value ranges and starts of at most a few times the scaled range only (the price
// differences left by a phase are of the order of its epsilon, and a jump straight to eps = 1
// costs about that many iterations).
TEST(PlainAuctionTest, BertsekasOddSchedules) {
  std::mt19937_64 g(77);
  const std::vector<std::vector<int64_t>> lists = {
      {1000, 1}, {7, 7, 7, 1}, {1, 50, 1}, {3, 1, 1, 1}, {4096, 256, 32, 2, 1}};
  const int kinds[] = {kTiny, kSignedSmall, kBinary, kRideShare, kIdenticalRows};
  const std::vector<BertsekasTuning> variants = TuningVariants();
  int checked = 0;
  for (int t = 0; t < 300; ++t) {
    const int n = static_cast<int>(Draw(g, 1, 7)), m = static_cast<int>(Draw(g, 1, 7));
    const Instance in = MakeInstance(kinds[t % 5], n, m, g);
    std::vector<int> r2c;
    const i128 opt = HungarianMax(PadWithZeros(in.values), &r2c);
    for (const auto& list : lists) {
      for (size_t v = 0; v < variants.size(); v += 1 + (t % 2)) {
        auto r = PlainBertsekasWithSchedule(in.values, in.ell_in, list, kBertsekasCap,
                                            variants[v]);
        ASSERT_TRUE(r.ok()) << r.status().ToString() << " kind " << KindName(in.kind) << " ell "
                            << in.ell_in << " list " << list[0] << " variant " << v;
        std::string err;
        ASSERT_EQ(I128ToString(CheckedValue(in.values, r->assignment, &err)), I128ToString(opt));
        ASSERT_EQ(err, "");
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 150 * 5 * 5 + 150 * 5 * 3);
}

TEST(PlainAuctionTest, RectangularAndDummies) {
  // n > m: exactly m robots get real tasks, the others -1.
  auto r = PlainBertsekas({{1}, {9}, {3}}, 8, {}, 1000);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->assignment, (std::vector<int>{-1, 0, -1}));
  // n < m: every robot gets a real task (the best one for it here).
  auto r2 = PlainBertsekas({{1, 9, 3}}, 8, {}, 1000);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->assignment, (std::vector<int>{1}));
  // Negative values: n > m still assigns every real task, even at a loss.
  auto r3 = PlainBertsekas({{-5}, {-3}}, 8, {}, 1000);
  ASSERT_TRUE(r3.ok());
  EXPECT_EQ(r3->assignment, (std::vector<int>{-1, 0}));
  auto p = PlainPaper({{-5}, {-3}}, 8, Repeat({{0, 0}, {0, 0}}, 1000), 8, 1, 1000);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->assignment, (std::vector<int>{-1, 0}));
}

TEST(PlainAuctionTest, RectangularHandWorked) {
  // 2 robots x 3 tasks, S = 3, eps = 1: V = [[15, 9, 0], [15, 12, 0]]. Iteration 1: both bid for
  // task 0, robot 0 with 15 - 9 + 1 = 7, robot 1 with 15 - 12 + 1 = 4; robot 0 wins at 7.
  // Iteration 2: robot 1 sees (8, 12, 0) and takes task 1 at 12 - 8 + 1 = 5. 5 + 4 = 9 > 3 + 5.
  auto r = PlainBertsekas({{5, 3, 0}, {5, 4, 0}}, 8, {}, 1000);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->assignment, (std::vector<int>{0, 1}));
  EXPECT_EQ(r->iterations, 2);
  EXPECT_EQ(r->phase_iterations, (std::vector<int>{2}));
  EXPECT_EQ(r->reverse_iterations, 0);
  // The transpose, 3 robots x 2 tasks: the tasks bid for the robots the same way.
  auto t = PlainBertsekas({{5, 5}, {3, 4}, {0, 0}}, 8, {}, 1000);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_EQ(t->assignment, (std::vector<int>{0, 1, -1}));
  EXPECT_EQ(t->iterations, 2);
  // Padded instead, the same optimum.
  BertsekasTuning padded;
  padded.rectangular = 0;
  auto p = PlainBertsekas({{5, 5}, {3, 4}, {0, 0}}, 8, {}, 1000, padded);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->assignment, (std::vector<int>{0, 1, -1}));
}

// The fleet's shapes (more rides than robots, and more robots than rides): optimal against the
// Hungarian solver, in far fewer iterations than the padded square auction.
TEST(PlainAuctionTest, RectangularRideShareShapes) {
  BertsekasTuning padded;
  padded.rectangular = 0;
  for (const auto& [n, m] : std::vector<std::pair<int, int>>{{3, 12}, {5, 20}, {10, 30}, {10, 4},
                                                             {3, 64}, {2, 3}, {7, 6}}) {
    long long rect_its = 0, padded_its = 0;
    for (uint64_t seed = 1; seed <= 10; ++seed) {
      const Matrix v = sim::RideShareInstance(n, m, 7000 + 100 * n + m + seed);
      std::vector<int> r2c;
      const i128 opt = HungarianMax(PadWithZeros(v), &r2c);
      auto r = PlainBertsekas(v, 9, {}, 100000);
      ASSERT_TRUE(r.ok()) << r.status().ToString();
      std::string err;
      ASSERT_EQ(I128ToString(CheckedValue(v, r->assignment, &err)), I128ToString(opt))
          << n << "x" << m << " seed " << seed;
      ASSERT_EQ(err, "");
      rect_its += r->iterations;
      if (m <= 30) {
        auto p = PlainBertsekas(v, 9, {}, 100000, padded);
        ASSERT_TRUE(p.ok());
        padded_its += p->iterations;
      }
    }
    std::printf("%d x %d ride-share: rectangular %.1f iterations, padded %.1f (mean of 10)\n", n,
                m, rect_its / 10.0, padded_its / 10.0);
    if (m <= 30 && (m >= 2 * n || n >= 2 * m)) {
      EXPECT_LT(rect_its, padded_its) << n << "x" << m;
    }
  }
}

// A price war: three robots want the same two tasks equally, a third task is worth far less.
// With eps = 1 from equal prices the war lasts about as many iterations as the scaled value gap;
// the quick phase gives up after kRectangularQuickIterations and epsilon scaling ends it in a
// few dozen, whatever the gap (here near 2^30).
TEST(PlainAuctionTest, RectangularPriceWarIsCutShort) {
  const int64_t big = int64_t{1} << 30;
  const Matrix v = {{big, big, 3, 0}, {big, big, 5, 0}, {big, big, 2, 1}};
  auto one = PlainRectangularOnePhase(v, 32, 1000);
  EXPECT_EQ(one.status().code(), StatusCode::kResourceExhausted);  // the war outlasts 1000
  auto r = PlainBertsekas(v, 32, {}, 1000);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  std::vector<int> r2c;
  std::string err;
  EXPECT_EQ(I128ToString(CheckedValue(v, r->assignment, &err)),
            I128ToString(HungarianMax(PadWithZeros(v), &r2c)));
  EXPECT_EQ(r->assignment[1], 2);  // the robot that values task 2 most takes it
  std::string phases;
  for (int k : r->phase_iterations) phases += " " + std::to_string(k);
  std::printf("price war: %d iterations, phases%s\n", r->iterations, phases.c_str());
  EXPECT_LT(r->iterations, 300);
  EXPECT_EQ(r->phase_iterations.size(), RectangularSchedule(32, 3).size() + 2);
  EXPECT_GE(r->reverse_iterations, 1);
}

TEST(PlainAuctionTest, RectangularSchedule) {
  // 2^9 * 11 / 256 = 22 -> 22, 2, 1.
  EXPECT_EQ(RectangularSchedule(9, 10), (std::vector<int64_t>{22, 2, 1}));
  EXPECT_EQ(RectangularSchedule(2, 1), (std::vector<int64_t>{1}));
  EXPECT_EQ(RectangularSchedule(62, 255).front(), kMaxScheduleEpsilon);
  EXPECT_EQ(RectangularSchedule(62, 255).back(), 1);
}

TEST(PlainAuctionTest, RectangularCompareBits) {
  EXPECT_EQ(RectangularCompareBits(9, 3), 9 + 2 + 3);
  EXPECT_EQ(RectangularCompareBits(16, 10), 16 + 4 + 3);
  EXPECT_EQ(RectangularCompareBits(8, 1), 8 + 1 + 3);
}

// The auto rules by shape (doc/auction.md): forward iterations only below M = 12 on square and
// near-square shapes, reverse iterations from 12 on and on padded wide shapes; the rectangular
// auction for n != m except near-square shapes from M = 6 to 11.
TEST(PlainAuctionTest, ResolveTuningByShape) {
  struct Want {
    int n, m, rectangular, reverse_after;
  };
  for (const Want& w : std::vector<Want>{{10, 10, 0, 0}, {11, 11, 0, 0}, {12, 12, 0, 12},
                                         {9, 10, 0, 0}, {10, 9, 0, 0}, {6, 5, 0, 0},
                                         {4, 5, 1, 0}, {8, 10, 1, 0}, {11, 12, 1, 0},
                                         {3, 12, 1, 0}}) {
    const BertsekasTuning r = ResolveTuning({}, w.n, w.m);
    EXPECT_EQ(r.rectangular, w.rectangular) << w.n << "x" << w.m;
    EXPECT_EQ(r.reverse_after, w.reverse_after) << w.n << "x" << w.m;
    EXPECT_EQ(NearSquareShape(w.n, w.m), w.n != w.m && w.rectangular == 0) << w.n << "x" << w.m;
  }
  // Padding asked for on a wide shape keeps reverse iterations for its dummies' price wars.
  BertsekasTuning padded;
  padded.rectangular = 0;
  EXPECT_EQ(ResolveTuning(padded, 3, 12).reverse_after, 12);
  EXPECT_EQ(ResolveTuning(padded, 9, 10).reverse_after, 0);
}

TEST(PlainAuctionTest, BertsekasCompareBits) {
  // ride-share 10 x 10 at ell 9: 9 + ceil(log2 110) = 16, eps term below it.
  EXPECT_EQ(BertsekasCompareBits(9, 10, 11, true), 16 + 3);
  EXPECT_EQ(BertsekasCompareBits(9, 10, 44, false), 16 + 6);
  // A huge epsilon dominates: ceil(log2 2^40) + ceil(log2 10) + ceil(log2 11) = 48.
  EXPECT_EQ(BertsekasCompareBits(9, 10, int64_t{1} << 40, true), 48 + 3);
}

// Forward iterations only compare with kBertsekasForwardHeadroomBits, on the bound proved at
// BertsekasRun: the reference checks the spread of every compared row and column against it and
// fails with Internal otherwise. Values at the ends of the range (all extremes, extremes and 0,
// near the top), every start-price variant and start divisors down to 1 (a first epsilon of
// 2^ell (M + 1), where the eps term of the bound rules). Every run is also optimal.
TEST(PlainAuctionTest, ForwardOnlyBoundHoldsAtTheEndsOfTheRange) {
  std::mt19937_64 g(20261224);
  for (int k = 0; k < 6000; ++k) {
    const int M = 1 + static_cast<int>(g() % 8);
    const int ell = 2 + static_cast<int>(g() % 40);
    const int64_t lo = -(int64_t{1} << (ell - 1)), hi = (int64_t{1} << (ell - 1)) - 1;
    const int kind = static_cast<int>(g() % 4);
    Matrix v(M, std::vector<int64_t>(M));
    for (auto& row : v) {
      for (auto& x : row) {
        const uint64_t u = g();
        if (kind == 0) x = lo + static_cast<int64_t>(u % static_cast<uint64_t>(hi - lo + 1));
        if (kind == 1) x = (u & 1) ? hi : lo;
        if (kind == 2) x = u % 3 == 0 ? hi : (u % 3 == 1 ? lo : 0);
        if (kind == 3) x = hi - static_cast<int64_t>(u % 3);
      }
    }
    BertsekasTuning t;
    t.reverse_after = 0;
    t.start_sweeps = static_cast<int>(g() % 3);
    t.mean_start = (g() & 1) != 0;
    EpsilonScheduleParams p;
    if (g() % 2) p.start_divisor = 1 + static_cast<int64_t>(g() % 1024);
    auto r = PlainBertsekas(v, ell, p, 1'000'000, t);
    ASSERT_TRUE(r.ok()) << "M=" << M << " ell=" << ell << " kind=" << kind << ": "
                        << r.status().ToString();
    std::vector<int> r2c;
    std::string err;
    ASSERT_EQ(I128ToString(CheckedValue(v, r->assignment, &err)),
              I128ToString(HungarianMax(v, &r2c)));
  }
}

TEST(PlainAuctionTest, PaperHandWorkedExamples) {
  // The paper's rule: u = v - p in original units, each robot takes the first maximum of the key
  // K = u * 2^r + rho, delta = gap of the true utilities, inc = min delta, inc <= 1 -> eps.
  // r = 1, M = 2: rho = [[0,1],[1,0]] makes K = [[2,3],[3,2]]: an immediate match.
  auto r = PlainPaper({{1, 1}, {1, 1}}, 8, {{{0, 1}, {1, 0}}}, 1, 1, 10);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->assignment, (std::vector<int>{1, 0}));
  EXPECT_EQ(r->iterations, 1);
  EXPECT_TRUE(r->phase_iterations.empty());
  // The same perturbation with identical rows in every iteration: both always pick the same
  // task, prices alternate: never a match (the livelock of one fixed perturbation).
  auto r2 = PlainPaper({{1, 1}, {1, 1}}, 8, Repeat({{1, 0}, {1, 0}}, 50), 1, 1, 50);
  ASSERT_FALSE(r2.ok());
  EXPECT_EQ(r2.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(r2.status().message(), "iteration cap of 50 reached");
  // Fresh noise breaks it. It 1: rho = [[1,0],[1,0]]: u = (1, 1) for both, K = (3, 2): both
  // pick 0, deltas 0, 0 -> inc = 0 <= 1 -> eps = 1, p = (1, 0). It 2: rho = [[0,1],[1,0]]:
  // u = (0, 1), K = (0, 3) and (1, 2): both pick 1, deltas 1, 1 -> eps, p = (1, 1). It 3: the
  // same rho, u = (0, 0): K = (0, 1) and (1, 0): robot 0 -> 1, robot 1 -> 0, a match. The prices
  // persist.
  auto r2b = PlainPaper({{1, 1}, {1, 1}}, 8, {{{1, 0}, {1, 0}}, {{0, 1}, {1, 0}}, {{0, 1}, {1, 0}}},
                        1, 1, 50);
  ASSERT_TRUE(r2b.ok()) << r2b.status().ToString();
  EXPECT_EQ(r2b->assignment, (std::vector<int>{1, 0}));
  EXPECT_EQ(r2b->iterations, 3);
  // Ties of the keys go to the lowest index: all-zero rho on [[2,2],[3,1]], r = 1. It 1: robot
  // 0 picks 0 (tie), robot 1 picks 0: C = (2, 0); deltas 0 and 2 -> inc = 0 <= 1 -> eps = 1;
  // p = (1, 0). It 2: robot 0: u = (1, 2) -> 1; robot 1: u = (2, 1) -> 0: a match.
  auto r3 = PlainPaper({{2, 2}, {3, 1}}, 8, Repeat({{0, 0}, {0, 0}}, 2), 1, 1, 10);
  ASSERT_TRUE(r3.ok());
  EXPECT_EQ(r3->assignment, (std::vector<int>{1, 0}));
  EXPECT_EQ(r3->iterations, 2);
  // Only the noise of the iterations that run matters: extra matrices are ignored.
  auto r3b = PlainPaper({{2, 2}, {3, 1}}, 8, Repeat({{0, 0}, {0, 0}}, 500), 1, 1, 10);
  ASSERT_TRUE(r3b.ok());
  EXPECT_EQ(r3b->iterations, 2);
  // A big gap (inc > 1) raises by the gap itself, r = 0 (no noise): v = [[9,0],[8,0]]. It 1:
  // both pick 0, deltas 9, 8 -> inc = 8: p = (8, 0). It 2: robot 0: u = (1, 0) -> 0; robot 1:
  // u = (0, 0) -> 0 (tie, lowest index); deltas 1, 0 -> inc = 0 -> 1: p = (9, 0). It 3: robot
  // 0: u = (0, 0) -> 0; robot 1: u = (-1, 0) -> 1: a match.
  auto r4 = PlainPaper({{9, 0}, {8, 0}}, 8, Repeat({{0, 0}, {0, 0}}, 3), 0, 1, 10);
  ASSERT_TRUE(r4.ok()) << r4.status().ToString();
  EXPECT_EQ(r4->assignment, (std::vector<int>{0, 1}));
  EXPECT_EQ(r4->iterations, 3);
  // The noise stays out of the prices: v = [[3,0],[3,0]], r = 1. It 1: rho = [[1,0],[0,1]]:
  // both pick 0 (u = (3, 0)), true gaps 3, 3 -> p = (3, 0) exactly. It 2: u = (0, 0) for both,
  // rho = [[0,1],[1,0]] splits the tie: a match. (Had the noise entered the bids, as in the old
  // rule on v * 2^r * M + rho, robot 1's perturbed gap 11/4 would have been the increment and
  // task 0 would have stayed the better one for both robots in it 2.)
  auto r5 = PlainPaper({{3, 0}, {3, 0}}, 8, {{{1, 0}, {0, 1}}, {{0, 1}, {1, 0}}}, 1, 1, 10);
  ASSERT_TRUE(r5.ok()) << r5.status().ToString();
  EXPECT_EQ(r5->assignment, (std::vector<int>{1, 0}));
  EXPECT_EQ(r5->iterations, 2);
  // eps replaces every increment <= 1: the same instance with eps = 5 and noise that keeps the
  // robots together. It 1 as above, p = (3, 0); it 2: rho = [[1,0],[1,0]]: both pick 0, gaps 0
  // -> inc = eps = 5: p = (8, 0). It 3: u = (-5, 0): both pick 1, gaps 5 -> p = (8, 5). It 4:
  // u = (-5, -5), rho = [[0,1],[1,0]]: a match.
  auto r6 = PlainPaper({{3, 0}, {3, 0}}, 8,
                       {{{1, 0}, {0, 1}}, {{1, 0}, {1, 0}}, {{1, 0}, {1, 0}}, {{0, 1}, {1, 0}}}, 1,
                       5, 10);
  ASSERT_TRUE(r6.ok()) << r6.status().ToString();
  EXPECT_EQ(r6->assignment, (std::vector<int>{1, 0}));
  EXPECT_EQ(r6->iterations, 4);
}

TEST(PlainAuctionTest, PaperCompareBits) {
  // r + max(ell + 1, ceil(log2 eps)) + 2, independent of M.
  EXPECT_EQ(PaperCompareBits(8, 8, 1), 19);
  EXPECT_EQ(PaperCompareBits(8, 0, 1), 11);
  EXPECT_EQ(PaperCompareBits(8, 8, 512), 19);   // ceil(log2 512) = 9 = ell + 1
  EXPECT_EQ(PaperCompareBits(8, 8, 513), 20);
  EXPECT_EQ(PaperCompareBits(2, 32, int64_t{1} << 20), 54);
  EXPECT_EQ(PaperCompareBits(62, 32, 1), 97);
}

TEST(PlainAuctionTest, PaperNotEnoughPerturbations) {
  // Needs exactly 3 iterations (see PaperHandWorkedExamples).
  const Perturbations three = {{{1, 0}, {1, 0}}, {{0, 1}, {1, 0}}, {{0, 1}, {1, 0}}};
  const Perturbations two(three.begin(), three.begin() + 2);
  auto r = PlainPaper({{1, 1}, {1, 1}}, 8, two, 1, 1, 50);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(r.status().message(), "not enough perturbations");
  auto none = PlainPaper({{1, 1}, {1, 1}}, 8, {}, 1, 1, 50);
  EXPECT_EQ(none.status().message(), "not enough perturbations");
  // The cap comes first: with a cap of 2 the run stops at the cap, not for lack of noise.
  auto capped = PlainPaper({{1, 1}, {1, 1}}, 8, two, 1, 1, 2);
  EXPECT_EQ(capped.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(capped.status().message(), "iteration cap of 2 reached");
  // Exactly as many matrices as iterations is enough.
  EXPECT_TRUE(PlainPaper({{1, 1}, {1, 1}}, 8, three, 1, 1, 3).ok());

  // On random instances: the run with k = iterations matrices (a prefix) gives the same answer,
  // with k - 1 it reports the shortage; never anything else.
  std::mt19937_64 g(5);
  int finished = 0;
  for (int t = 0; t < 200; ++t) {
    const int n = static_cast<int>(Draw(g, 1, 6)), m = static_cast<int>(Draw(g, 1, 6));
    const Instance in = MakeInstance(t % kNumKinds, n, m, g);
    const int M = std::max(n, m);
    const uint64_t seed = g();
    const auto full = PerturbationsFromSeed(M, 8, 400, seed);
    auto res = PlainPaper(in.values, in.ell_in, full, 8, 2, 400);
    if (!res.ok()) {
      ASSERT_EQ(res.status().code(), StatusCode::kResourceExhausted);
      continue;
    }
    const int k = res->iterations;
    auto exact = PlainPaper(in.values, in.ell_in, PerturbationsFromSeed(M, 8, k, seed), 8, 2, 400);
    ASSERT_TRUE(exact.ok());
    EXPECT_EQ(exact->assignment, res->assignment);
    EXPECT_EQ(exact->iterations, k);
    auto fewer = PlainPaper(in.values, in.ell_in, PerturbationsFromSeed(M, 8, k - 1, seed), 8, 2,
                            400);
    EXPECT_EQ(fewer.status().message(), "not enough perturbations");
    ++finished;
  }
  EXPECT_GT(finished, 50);
}

// Fresh noise every iteration against one fixed matrix for the whole run (the old protocol), on
// square ride-share instances: fewer runs hit the cap, and every finished run is optimal.
TEST(PlainAuctionTest, PaperFreshNoiseAgainstFixed) {
  constexpr int kCap = 500;
  std::mt19937_64 g(11);
  int capped_fixed = 0, capped_fresh = 0, runs = 0;
  for (int m : {4, 6, 8}) {
    for (int t = 0; t < 20; ++t) {
      const Matrix v = sim::RideShareInstance(m, m, g());
      std::vector<int> r2c;
      const i128 opt = HungarianMax(v, &r2c);
      const Matrix rho = PerturbationsFromSeed(m, 8, 1, g())[0];
      auto fixed = PlainPaper(v, 9, Repeat(rho, kCap), 8, 1, kCap);
      auto fresh = PaperFresh(v, 9, 8, 1, kCap, g());
      for (const auto* r : {&fixed, &fresh}) {
        if (r->ok()) {
          std::string err;
          ASSERT_EQ(I128ToString(CheckedValue(v, (*r)->assignment, &err)), I128ToString(opt));
          ASSERT_EQ(err, "");
        } else {
          ASSERT_EQ(r->status().code(), StatusCode::kResourceExhausted);
        }
      }
      capped_fixed += fixed.ok() ? 0 : 1;
      capped_fresh += fresh.ok() ? 0 : 1;
      ++runs;
    }
  }
  std::printf("paper, ride-share 4x4, 6x6, 8x8, cap %d: %d runs, %d capped with one fixed "
              "perturbation, %d with fresh noise\n",
              kCap, runs, capped_fixed, capped_fresh);
  EXPECT_LT(capped_fresh, capped_fixed);
}

// The paper's rule (Protocol 2, lines 5-24) in a few lines, written here from the paper and not
// from PlainPaper: each robot takes its highest utility v - p (equal utilities: the larger
// noise, then the lower index); inc = the smallest gap between a robot's two best utilities,
// inc <= 1 -> eps; every task chosen more than once gets p += inc. Square instances only.
// Returns the iteration of the match, or 0 if there was none within `cap`.
int PaperRuleSimulation(const Matrix& v, const Perturbations& noise, int64_t eps, int cap) {
  const size_t M = v.size();
  std::vector<int64_t> p(M, 0);
  for (int it = 0; it < cap; ++it) {
    std::vector<int> demand(M, 0);
    int64_t inc = std::numeric_limits<int64_t>::max();
    for (size_t i = 0; i < M; ++i) {
      std::vector<int64_t> u(M);
      for (size_t j = 0; j < M; ++j) u[j] = v[i][j] - p[j];
      size_t best = 0;
      for (size_t j = 1; j < M; ++j) {
        if (u[j] > u[best] || (u[j] == u[best] && noise[it][i][j] > noise[it][i][best])) best = j;
      }
      ++demand[best];
      std::sort(u.begin(), u.end(), std::greater<>());
      inc = std::min(inc, M > 1 ? u[0] - u[1] : 0);
    }
    if (std::all_of(demand.begin(), demand.end(), [](int d) { return d == 1; })) return it + 1;
    if (inc <= 1) inc = eps;
    for (size_t j = 0; j < M; ++j) p[j] += demand[j] > 1 ? inc : 0;
  }
  return 0;
}

// scripts/experiment's ride-share cells at eps = 1 (same instances, seeds 1000 + 100 m + 1 + i,
// the noise and cap of tools/experiment_plain.cc): PlainPaper hits the cap no more often than
// the independent simulation, and with the same noise both take the same number of iterations.
TEST(PlainAuctionTest, PaperMatchesIndependentSimulationOnExperimentCells) {
  constexpr int kCap = 2000;  // scripts/experiment's PAPER_CAP
  for (int m : {5, 10}) {
    int ours_capped = 0, sim_capped = 0, same = 0;
    std::vector<int> finished;
    for (int i = 0; i < 30; ++i) {
      const uint64_t seed = 1000 + 100 * static_cast<uint64_t>(m) + 1 + i;
      const Matrix v = sim::RideShareInstance(m, m, seed);
      const Perturbations noise = PerturbationsFromSeed(m, 8, kCap, seed ^ 0x9e3779b97f4a7c15ULL);
      auto ours = PlainPaper(v, sim::BitsForValues(v), noise, 8, 1, kCap);
      const int theirs = PaperRuleSimulation(v, noise, 1, kCap);
      if (ours.ok()) {
        std::vector<int> r2c;
        std::string err;
        EXPECT_EQ(I128ToString(CheckedValue(v, ours->assignment, &err)),
                  I128ToString(HungarianMax(v, &r2c)));
        finished.push_back(ours->iterations);
      } else {
        ASSERT_EQ(ours.status().code(), StatusCode::kResourceExhausted) << ours.status().ToString();
        ++ours_capped;
      }
      sim_capped += theirs == 0;
      same += (ours.ok() ? ours->iterations : 0) == theirs;
    }
    std::sort(finished.begin(), finished.end());
    std::printf("paper rule, ride-share %dx%d, eps 1, cap %d: PlainPaper %d capped (median %d of "
                "the finished), independent simulation %d capped, %d of 30 identical\n",
                m, m, kCap, ours_capped, finished.empty() ? 0 : finished[finished.size() / 2],
                sim_capped, same);
    EXPECT_LE(ours_capped, sim_capped) << m << "x" << m;
    EXPECT_EQ(same, 30) << m << "x" << m;
  }
}

// Random small instances at several eps (up to the largest the MPC protocol accepts, 2^20), r
// in {0, 1, 8}: PlainPaper and the independent simulation agree exactly, and PlainPaper's range
// check (PaperCompareBits) never fires.
TEST(PlainAuctionTest, PaperMatchesIndependentSimulationAcrossEpsilon) {
  std::mt19937_64 g(99);
  int agreed = 0, finished = 0;
  for (int t = 0; t < 300; ++t) {
    const int M = static_cast<int>(Draw(g, 1, 6));
    const int r = std::vector<int>{0, 1, 8}[t % 3];
    const int64_t eps = std::vector<int64_t>{1, 2, 3, 64, int64_t{1} << 20}[(t / 3) % 5];
    const int64_t hi = std::vector<int64_t>{2, 100, 100000}[(t / 15) % 3];
    Matrix v(M, std::vector<int64_t>(M));
    for (auto& row : v)
      for (auto& x : row) x = Draw(g, -hi, hi);
    const Perturbations noise = PerturbationsFromSeed(M, r, 300, g());
    auto ours = PlainPaper(v, sim::BitsForValues(v), noise, r, eps, 300);
    ASSERT_TRUE(ours.ok() || ours.status().code() == StatusCode::kResourceExhausted)
        << ours.status().ToString();
    const int theirs = PaperRuleSimulation(v, noise, eps, 300);
    agreed += (ours.ok() ? ours->iterations : 0) == theirs;
    finished += ours.ok();
  }
  EXPECT_EQ(agreed, 300);
  EXPECT_GE(finished, 150);
}

// The 5 x 5 ride-share instance of issue 13 (value = rounded distance): the paper's rule
// finishes it for every one of 200 noise seeds within 400 iterations (perturbed bids did not).
TEST(PlainAuctionTest, PaperIssueInstanceFinishesForEveryNoiseSeed) {
  const Matrix v = {{48, 74, 47, 30, 58}, {55, 81, 53, 36, 62}, {45, 67, 45, 28, 65},
                    {48, 30, 51, 57, 81}, {20, 41, 18, 30, 15}};
  std::vector<int> r2c;
  const i128 opt = HungarianMax(v, &r2c);
  int worst = 0;
  for (uint64_t seed = 1; seed <= 200; ++seed) {
    auto r = PlainPaper(v, 8, PerturbationsFromSeed(5, 8, 400, seed), 8, 1, 400);
    ASSERT_TRUE(r.ok()) << "noise seed " << seed << ": " << r.status().ToString();
    std::string err;
    EXPECT_EQ(I128ToString(CheckedValue(v, r->assignment, &err)), I128ToString(opt));
    worst = std::max(worst, r->iterations);
  }
  std::printf("issue 13 instance: 200 noise seeds finish, at most %d iterations\n", worst);
}

TEST(PlainAuctionTest, PerturbationsFromSeed) {
  const auto a = PerturbationsFromSeed(3, 8, 10, 42);
  ASSERT_EQ(a.size(), 10u);
  EXPECT_EQ(a, PerturbationsFromSeed(3, 8, 10, 42));  // deterministic
  EXPECT_NE(a, PerturbationsFromSeed(3, 8, 10, 43));
  // Prefix-stable.
  const auto b = PerturbationsFromSeed(3, 8, 4, 42);
  ASSERT_EQ(b.size(), 4u);
  EXPECT_TRUE(std::equal(b.begin(), b.end(), a.begin()));
  // The documented draw: top r bits of mt19937_64(seed), matrix by matrix, row by row.
  std::mt19937_64 gen(42);
  bool distinct = false;
  for (const Matrix& rho : a) {
    ASSERT_EQ(rho.size(), 3u);
    for (const auto& row : rho) {
      ASSERT_EQ(row.size(), 3u);
      for (int64_t x : row) {
        EXPECT_EQ(x, static_cast<int64_t>(gen() >> 56));
        distinct = distinct || x != a[0][0][0];
      }
    }
  }
  EXPECT_TRUE(distinct);
  // Range for every r, including 0 (all zero) and 32.
  for (int r = 0; r <= 32; ++r) {
    const auto p = PerturbationsFromSeed(2, r, 50, static_cast<uint64_t>(r));
    int64_t mx = 0;
    for (const Matrix& rho : p)
      for (const auto& row : rho)
        for (int64_t x : row) {
          ASSERT_GE(x, 0);
          ASSERT_LT(x, int64_t{1} << r);
          mx = std::max(mx, x);
        }
    if (r == 0) {
      EXPECT_EQ(mx, 0);
    }
    if (r >= 4) {
      EXPECT_GE(mx, (int64_t{1} << r) / 2);  // 200 draws reach the upper half
    }
  }
  EXPECT_TRUE(PerturbationsFromSeed(0, 8, 5, 1).empty());
  EXPECT_TRUE(PerturbationsFromSeed(3, 8, 0, 1).empty());
}

TEST(PlainAuctionTest, IterationCap) {
  const Matrix v = {{1, 1}, {1, 1}};
  auto r = PlainBertsekasWithSchedule(v, 8, {1}, 1, PlainForward());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(r.status().message(), "iteration cap of 1 reached");
  // Exactly enough iterations is fine.
  EXPECT_TRUE(PlainBertsekasWithSchedule(v, 8, {1}, 2, PlainForward()).ok());
  // The cap counts over all phases, under every tuning.
  for (const BertsekasTuning& t : TuningVariants()) {
    const EpsilonScheduleParams sp;
    auto full = PlainBertsekas(v, 8, sp, 1000, t);
    ASSERT_TRUE(full.ok());
    EXPECT_TRUE(PlainBertsekas(v, 8, sp, full->iterations, t).ok());
    auto short_run = PlainBertsekas(v, 8, sp, full->iterations - 1, t);
    ASSERT_FALSE(short_run.ok());
    EXPECT_EQ(short_run.status().code(), StatusCode::kResourceExhausted);
  }
  // Paper: a match in the last allowed iteration is fine.
  const Perturbations zeros = Repeat({{0, 0}, {0, 0}}, 10);
  EXPECT_TRUE(PlainPaper({{2, 2}, {3, 1}}, 8, zeros, 1, 1, 2).ok());
  EXPECT_EQ(PlainPaper({{2, 2}, {3, 1}}, 8, zeros, 1, 1, 1).status().code(),
            StatusCode::kResourceExhausted);
}

TEST(PlainAuctionTest, InputValidation) {
  auto expect_invalid = [](const Status& s, const std::string& message) {
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << s.ToString();
    EXPECT_EQ(s.message(), message);
  };
  expect_invalid(ValidateAuctionInput({}, 32), "no robots: n must be at least 1");
  expect_invalid(ValidateAuctionInput({{}}, 32), "no tasks: m must be at least 1");
  expect_invalid(ValidateAuctionInput({{1, 2, 3, 4, 5}, {1, 2, 3, 4, 5}, {1, 2, 3, 4, 5},
                                       {1, 2, 3, 4}},
                                      32),
                 "row 3 has 4 values, expected 5");
  const int64_t big = int64_t{1} << 31;  // just outside the signed 32-bit range
  auto s = ValidateAuctionInput({{0, 0, 0}, {0, 0, big}}, 32);
  expect_invalid(s, "value at row 1, task 2 is outside the signed 32-bit range");
  EXPECT_EQ(s.message().find(std::to_string(big)), std::string::npos);  // never the value
  expect_invalid(ValidateAuctionInput({{0, -big - 1}}, 32),
                 "value at row 0, task 1 is outside the signed 32-bit range");
  EXPECT_TRUE(ValidateAuctionInput({{big - 1, -big}}, 32).ok());
  EXPECT_TRUE(ValidateAuctionInput({{1, -2}}, 2).ok());
  expect_invalid(ValidateAuctionInput({{2}}, 2),
                 "value at row 0, task 0 is outside the signed 2-bit range");
  const int64_t b62 = int64_t{1} << 61;
  EXPECT_TRUE(ValidateAuctionInput({{b62 - 1, -b62}}, 62).ok());
  expect_invalid(ValidateAuctionInput({{b62}}, 62),
                 "value at row 0, task 0 is outside the signed 62-bit range");
  expect_invalid(ValidateAuctionInput({{1}}, 1), "ell_in must be in [2, 62], got 1");
  expect_invalid(ValidateAuctionInput({{1}}, 63), "ell_in must be in [2, 62], got 63");

  // Every entry point validates.
  const Matrix bad = {{1, 2}, {3}};
  EXPECT_EQ(PlainBertsekas(bad, 32, {}, 100).status().message(), "row 1 has 1 values, expected 2");
  EXPECT_EQ(PlainBertsekasWithSchedule(bad, 32, {1}, 100).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(PlainPaper(bad, 32, {{{0, 0}, {0, 0}}}, 8, 1, 100).status().code(),
            StatusCode::kInvalidArgument);

  const Matrix ok = {{1, 2}, {3, 4}};
  expect_invalid(PlainBertsekas(ok, 32, {}, 0).status(),
                 "max_iterations must be at least 1, got 0");
  expect_invalid(PlainBertsekas(ok, 32, {-1, 4}, 10).status(),
                 "epsilon schedule start_divisor must be at least 1 (or 0: auto), got -1");
  expect_invalid(PlainBertsekas(ok, 32, {4, 1}, 10).status(),
                 "epsilon schedule theta must be at least 2, got 1");
  expect_invalid(PlainBertsekasWithSchedule(ok, 32, {}, 10).status(),
                 "epsilon schedule is empty");
  expect_invalid(PlainBertsekasWithSchedule(ok, 32, {4, 0, 1}, 10).status(),
                 "epsilon 1 of the schedule is 0, must be at least 1");
  expect_invalid(PlainBertsekasWithSchedule(ok, 32, {4, 2}, 10).status(),
                 "the last epsilon of the schedule must be 1, got 2");

  // Paper: perturbation shapes and ranges (every matrix, also those after the last iteration
  // that runs), r_bits, eps.
  const Matrix z = {{0, 0}, {0, 0}};
  expect_invalid(PlainPaper(ok, 32, {{{0, 0}}}, 8, 1, 10).status(),
                 "perturbation 0 has 1 rows, expected 2");
  expect_invalid(PlainPaper(ok, 32, {z, {{0, 0}, {0}}}, 8, 1, 10).status(),
                 "perturbation 1 row 1 has 1 entries, expected 2");
  expect_invalid(PlainPaper(ok, 32, {z, z, {{0, 0}, {0, 256}}}, 8, 1, 10).status(),
                 "perturbation 2 at row 1, task 1 is outside [0, 2^8)");
  expect_invalid(PlainPaper(ok, 32, {{{0, -1}, {0, 0}}}, 8, 1, 10).status(),
                 "perturbation 0 at row 0, task 1 is outside [0, 2^8)");
  expect_invalid(PlainPaper(ok, 32, {{{0, 1}, {0, 0}}}, 0, 1, 10).status(),
                 "perturbation 0 at row 0, task 1 is outside [0, 2^0)");
  expect_invalid(PlainPaper(ok, 32, {z}, 33, 1, 10).status(),
                 "r_bits must be in [0, 32], got 33");
  expect_invalid(PlainPaper(ok, 32, {z}, -1, 1, 10).status(),
                 "r_bits must be in [0, 32], got -1");
  expect_invalid(PlainPaper(ok, 32, {z}, 8, 0, 10).status(), "eps must be at least 1, got 0");
  expect_invalid(PlainPaper(ok, 32, {z}, 8, 1, 0).status(),
                 "max_iterations must be at least 1, got 0");
  // Rectangular input: the perturbations are M x M (padded).
  auto rect = PlainPaper({{1, 2, 3}}, 32, {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, 8, 1, 100);
  ASSERT_TRUE(rect.ok()) << rect.status().ToString();
  EXPECT_EQ(rect->assignment, (std::vector<int>{2}));
  EXPECT_EQ(rect->iterations, 1);
  expect_invalid(PlainPaper({{1, 2, 3}}, 32, {{{0, 1, 2}}}, 8, 1, 100).status(),
                 "perturbation 0 has 1 rows, expected 3");
}

TEST(PlainAuctionTest, PadToSquare) {
  int M = 0;
  auto p = PadToSquare({{1, 2, 3}}, &M);
  EXPECT_EQ(M, 3);
  EXPECT_EQ(p, (Matrix{{1, 2, 3}, {0, 0, 0}, {0, 0, 0}}));
  p = PadToSquare({{1}, {2}}, &M);
  EXPECT_EQ(M, 2);
  EXPECT_EQ(p, (Matrix{{1, 0}, {2, 0}}));
  p = PadToSquare({{1, 2}, {3, 4}}, nullptr);
  EXPECT_EQ(p, (Matrix{{1, 2}, {3, 4}}));
}

TEST(EpsilonScheduleTest, StrictlyDecreasingEndingWithOne) {
  const int64_t divisors[] = {1, 2, 3, 8, 64, 1000, int64_t{1} << 40, INT64_MAX};
  const int64_t thetas[] = {2, 3, 4, 5, 6, 8, 10, 16, 1000};
  for (int M = 1; M <= 40; M += 3) {
    for (int ell = 2; ell <= 62; ++ell) {
      for (int64_t d : divisors) {
        for (int64_t th : thetas) {
          const EpsilonScheduleParams p{d, th};
          const auto eps = EpsilonSchedule(M, ell, p, false);
          ASSERT_FALSE(eps.empty());
          ASSERT_EQ(eps.back(), 1);
          for (size_t k = 1; k < eps.size(); ++k) {
            ASSERT_LT(eps[k], eps[k - 1]);
            ASSERT_EQ(eps[k], std::max<int64_t>(1, eps[k - 1] / th));
          }
          ASSERT_LE(eps[0], kMaxScheduleEpsilon);
          // eps_1 = ceil(2^ell (M+1) / d), clamped.
          const i128 num = (static_cast<i128>(1) << ell) * (M + 1);
          i128 start = (num + d - 1) / d;
          if (start > kMaxScheduleEpsilon) start = kMaxScheduleEpsilon;
          ASSERT_TRUE(static_cast<i128>(eps[0]) == start) << "M=" << M << " ell=" << ell;
          ASSERT_EQ(eps, EpsilonSchedule(M, ell, p, true));  // deterministic; explicit d
        }
      }
    }
  }
  // The defaults: an auto start divisor, by whether the run has reverse iterations.
  const auto fwd = EpsilonSchedule(10, 32, EpsilonScheduleParams{}, true);
  const auto rev = EpsilonSchedule(10, 32, EpsilonScheduleParams{}, false);
  EXPECT_EQ(fwd, EpsilonSchedule(10, 32, {kForwardStartDivisor, 10}, false));
  EXPECT_EQ(rev, EpsilonSchedule(10, 32, {kReverseStartDivisor, 10}, true));
  EXPECT_EQ(fwd.front(), (int64_t{11} << 32) / 512);
  EXPECT_EQ(rev.front(), (int64_t{11} << 32) / 128);
  EXPECT_EQ(fwd.back(), 1);
  EXPECT_GT(fwd.size(), 1u);
  // Out-of-range arguments are clamped rather than looping or overflowing.
  EXPECT_EQ(EpsilonSchedule(0, 1, {-5, 0}, false).back(), 1);
  EXPECT_EQ(EpsilonSchedule(1000000, 62, {1, 2}, false)[0], kMaxScheduleEpsilon);
}

TEST(InstancesTest, DeterministicAndInRange) {
  const Matrix a = sim::RideShareInstance(4, 6, 99);
  EXPECT_EQ(a, sim::RideShareInstance(4, 6, 99));
  EXPECT_NE(a, sim::RideShareInstance(4, 6, 100));
  ASSERT_EQ(a.size(), 4u);
  for (const auto& row : a) {
    ASSERT_EQ(row.size(), 6u);
    for (int64_t x : row) {
      EXPECT_GE(x, 0);
      EXPECT_LE(x, 142);  // round(100 * sqrt(2))
    }
  }
  const Matrix u = sim::UniformInstance(5, 3, -7, 7, 1);
  EXPECT_EQ(u, sim::UniformInstance(5, 3, -7, 7, 1));
  ASSERT_EQ(u.size(), 5u);
  bool saw_lo = false, saw_hi = false;
  const Matrix big = sim::UniformInstance(30, 30, -2, 2, 5);
  for (const auto& row : big)
    for (int64_t x : row) {
      EXPECT_GE(x, -2);
      EXPECT_LE(x, 2);
      saw_lo = saw_lo || x == -2;
      saw_hi = saw_hi || x == 2;
    }
  EXPECT_TRUE(saw_lo && saw_hi);
  const Matrix full = sim::UniformInstance(2, 2, INT64_MIN, INT64_MAX, 3);
  EXPECT_EQ(full.size(), 2u);
  EXPECT_EQ(sim::UniformInstance(1, 1, 5, 5, 3), (Matrix{{5}}));
}

TEST(InstancesTest, BitsForValues) {
  EXPECT_EQ(sim::BitsForValues({{0}}), 2);
  EXPECT_EQ(sim::BitsForValues({{1, -2}}), 2);
  EXPECT_EQ(sim::BitsForValues({{2}}), 3);
  EXPECT_EQ(sim::BitsForValues({{-3}}), 3);
  EXPECT_EQ(sim::BitsForValues({{142}}), 9);
  EXPECT_EQ(sim::BitsForValues({{100000}}), 18);
  EXPECT_EQ(sim::BitsForValues({{-(int64_t{1} << 31)}}), 32);
  EXPECT_EQ(sim::BitsForValues({{int64_t{1} << 31}}), 33);
  EXPECT_EQ(sim::BitsForValues({{INT64_MIN, INT64_MAX}}), 64);
  EXPECT_EQ(sim::BitsForValues({}), 2);
  // Consistent with ValidateAuctionInput.
  std::mt19937_64 g(3);
  for (int t = 0; t < 2000; ++t) {
    const int64_t x = static_cast<int64_t>(g()) >> Draw(g, 0, 62);
    const int ell = sim::BitsForValues({{x}});
    if (ell <= 62) {
      EXPECT_TRUE(ValidateAuctionInput({{x}}, ell).ok());
      if (ell > 2) {
        EXPECT_FALSE(ValidateAuctionInput({{x}}, ell - 1).ok());
      }
    }
  }
}

}  // namespace
}  // namespace privauction
