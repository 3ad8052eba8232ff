// The exact per-iteration traffic of a bertsekas auction (cost_model.h,
// BertsekasIterationCost) against the engine's counters: the same instance is run with an
// iteration cap of k and of k + 1 (the run stops at the cap with all counters intact), and the
// difference, one steady-state iteration, must equal the formula exactly: rounds, frames and
// bytes of all parties, for every relay, argmax method, square opening and randomness, with and
// without reverse iterations.
#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>
#include <random>
#include <string>

#include "privauction/auction.h"
#include "privauction/cost_model.h"
#include "privauction/local_cluster.h"

namespace privauction {
namespace {

// Under qemu (scripts/test-cross sets PRIVAUCTION_AUCTION_SCALE below 1; the 7-party shapes
// took minutes each on armhf) the tests run the variants k = 0, 4, 8, 12 and 15 of 16: both
// relays, argmax methods, square openings and randomness modes, not every combination.
bool SkipVariantUnderQemu(int k) {
  const char* scale = std::getenv("PRIVAUCTION_AUCTION_SCALE");
  return scale != nullptr && std::atof(scale) < 1 && k % 4 != 0 && k != 15;
}

using Values = std::vector<std::vector<int64_t>>;

struct Counters {
  Status status;
  RoundCost cost;  // rounds of party 0; frames and bytes of all parties
  bool prss = false;
};

Counters RunCapped(const Values& v, int parties, AuctionParams p, int cap, Relay relay,
                   RandomnessMode randomness, Security security = Security::kSemiHonest) {
  const int n = static_cast<int>(v.size()), m = static_cast<int>(v[0].size());
  p.max_iterations = cap;
  ClusterOptions o;
  o.parties = parties;
  o.engine.relay = relay;
  o.engine.randomness = randomness;
  o.engine.security = security;
  o.engine.receive_timeout = std::chrono::milliseconds(60000);
  auto r = RunLocalCluster(Field::Mersenne127(), o, [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    const std::vector<int64_t> row = e.self() < n ? v[e.self()] : std::vector<int64_t>{};
    return RunAuction(e, AuctionShape{n, m}, p, row).status();
  });
  Counters c;
  if (!r.ok()) {
    c.status = r.status();
    return c;
  }
  c.status = (*r)[0].status;
  c.prss = (*r)[0].uses_prss;
  c.cost.rounds = (*r)[0].total_stats.rounds;
  for (const PartyOutcome& out : *r) {
    c.cost.messages += out.total_stats.messages_sent;
    c.cost.bytes += out.total_stats.bytes_sent;
  }
  return c;
}

RoundCost Minus(const RoundCost& a, const RoundCost& b) {
  return RoundCost{a.rounds - b.rounds, a.messages - b.messages, a.bytes - b.bytes};
}

// An n x m instance the plaintext auction needs more than `iterations` iterations for (for the
// rectangular auction: a few robots or tasks fighting over fewer good items than there are of
// them).
// Empty if 100,000 tries found none (with two bidders the rectangular auction never takes more
// than 2 iterations).
Values SlowInstance(int n, int m, const AuctionParams& p, int iterations, uint64_t seed) {
  std::mt19937_64 g(seed);
  for (int tries = 0; tries < 100000; ++tries) {
    Values v(n, std::vector<int64_t>(m));
    for (auto& row : v) {
      for (auto& x : row) x = static_cast<int64_t>(g() % 401) - 200;
    }
    auto ref = PlainBertsekas(v, p.ell, p.schedule, 1000, p.bertsekas);
    if (ref.ok() && ref->iterations > iterations) return v;
  }
  return {};
}

struct Case {
  int parties;
  int M;
};

class IterationCostTest : public testing::TestWithParam<Case> {};

// The square tests' parameters: one start sweep, reverse iterations after `reverse_after`.
AuctionParams SquareParams(int reverse_after) {
  AuctionParams p;
  p.ell = 10;
  p.bertsekas.reverse_after = reverse_after;
  p.bertsekas.start_sweeps = 1;
  return p;
}

TEST_P(IterationCostTest, OneIterationEqualsTheFormula) {
  const int N = GetParam().parties, M = GetParam().M;
  for (int reverse_after : {0, 12}) {
    AuctionParams p = SquareParams(reverse_after);
    const Values v = SlowInstance(M, M, p, 3, 1000 * N + M);
    ASSERT_FALSE(v.empty());
    for (int k = 0; k < 16; ++k) {
      if (SkipVariantUnderQemu(k)) continue;
      const Relay relay = (k & 1) ? Relay::kKing : Relay::kAllToAll;
      p.variants.argmax = (k & 2) ? ArgmaxMethod::kTournament : ArgmaxMethod::kAllPairs;
      p.variants.squares = (k & 4) ? SquareOpening::kDirect : SquareOpening::kReduced;
      const RandomnessMode randomness =
          (k & 8) ? RandomnessMode::kInteractive : RandomnessMode::kPrss;
      const std::string name = "N=" + std::to_string(N) + " M=" + std::to_string(M) +
                               " reverse_after=" + std::to_string(reverse_after) + " " +
                               VariantsText(relay, p.variants) +
                               ((k & 8) ? " interactive" : " prss");
      const Counters one = RunCapped(v, N, p, 1, relay, randomness);
      const Counters two = RunCapped(v, N, p, 2, relay, randomness);
      ASSERT_EQ(one.status.code(), StatusCode::kResourceExhausted) << name << one.status.ToString();
      ASSERT_EQ(two.status.code(), StatusCode::kResourceExhausted) << name << two.status.ToString();
      ASSERT_EQ(one.prss, (k & 8) == 0) << name;
      const RoundCost measured = Minus(two.cost, one.cost);
      const RoundCost formula = BertsekasIterationCost(AuctionCostShape(p, M, M, N, one.prss),
                                                       relay, p.variants);
      EXPECT_EQ(measured.rounds, formula.rounds) << name;
      EXPECT_EQ(measured.messages, formula.messages) << name;
      EXPECT_EQ(measured.bytes, formula.bytes) << name;
      if (k == 0 || k == 15) {  // a later iteration costs the same
        const Counters three = RunCapped(v, N, p, 3, relay, randomness);
        ASSERT_EQ(three.status.code(), StatusCode::kResourceExhausted) << name;
        const RoundCost later = Minus(three.cost, two.cost);
        EXPECT_EQ(later.rounds, formula.rounds) << name;
        EXPECT_EQ(later.messages, formula.messages) << name;
        EXPECT_EQ(later.bytes, formula.bytes) << name;
      }
    }
  }
}

struct RectCase {
  int parties, n, m;
};

// Variant k in [0, 16) of the rectangular cost tests: the relay, argmax, squares and randomness
// by its bits (p->variants set), and a name for the failure messages.
struct RectVariant {
  Relay relay;
  RandomnessMode randomness;
  std::string name;
};
RectVariant SetRectVariant(int k, const RectCase& c, AuctionParams* p) {
  RectVariant v;
  v.relay = (k & 1) ? Relay::kKing : Relay::kAllToAll;
  p->variants.argmax = (k & 2) ? ArgmaxMethod::kTournament : ArgmaxMethod::kAllPairs;
  p->variants.squares = (k & 4) ? SquareOpening::kDirect : SquareOpening::kReduced;
  v.randomness = (k & 8) ? RandomnessMode::kInteractive : RandomnessMode::kPrss;
  v.name = "N=" + std::to_string(c.parties) + " " + std::to_string(c.n) + "x" +
           std::to_string(c.m) + " " + VariantsText(v.relay, p->variants) +
           ((k & 8) ? " interactive" : " prss");
  return v;
}

class RectangularCostTest : public testing::TestWithParam<RectCase> {};

TEST_P(RectangularCostTest, OneIterationEqualsTheFormula) {
  const RectCase c = GetParam();
  AuctionParams p;
  p.ell = 10;
  const Values v = SlowInstance(c.n, c.m, p, 3, 100 * c.parties + 10 * c.n + c.m);
  ASSERT_FALSE(v.empty()) << "no instance needs more than 3 iterations";
  for (int k = 0; k < 16; ++k) {
    if (SkipVariantUnderQemu(k)) continue;
    const RectVariant var = SetRectVariant(k, c, &p);
    const Relay relay = var.relay;
    const RandomnessMode randomness = var.randomness;
    const std::string& name = var.name;
    const CostShape shape = AuctionCostShape(p, c.n, c.m, c.parties, (k & 8) == 0);
    ASSERT_EQ(shape.rows, std::min(c.n, c.m)) << name;
    ASSERT_EQ(shape.cols, std::max(c.n, c.m)) << name;
    const Counters one = RunCapped(v, c.parties, p, 1, relay, randomness);
    const Counters two = RunCapped(v, c.parties, p, 2, relay, randomness);
    const Counters three = RunCapped(v, c.parties, p, 3, relay, randomness);
    ASSERT_EQ(one.status.code(), StatusCode::kResourceExhausted) << name << one.status.ToString();
    ASSERT_EQ(two.status.code(), StatusCode::kResourceExhausted) << name << two.status.ToString();
    ASSERT_EQ(three.status.code(), StatusCode::kResourceExhausted) << name;
    ASSERT_EQ(one.prss, (k & 8) == 0) << name;
    const RoundCost formula = BertsekasIterationCost(shape, relay, p.variants);
    for (const RoundCost& measured : {Minus(two.cost, one.cost), Minus(three.cost, two.cost)}) {
      EXPECT_EQ(measured.rounds, formula.rounds) << name;
      EXPECT_EQ(measured.messages, formula.messages) << name;
      EXPECT_EQ(measured.bytes, formula.bytes) << name;
    }
  }
}

// An n x m instance (n != m) whose rectangular auction has a price war: the quick phase does not
// finish, and the reverse clean-up runs at least 3 iterations, after at most 20 before it
// (returned in *before). Near-equal rows on the bidders' side make the war.
Values CleanUpInstance(int n, int m, uint64_t seed, int* before) {
  std::mt19937_64 g(seed);
  const int C = std::max(n, m);
  for (int tries = 0; tries < 1000000; ++tries) {
    std::vector<int64_t> base(C);
    for (auto& b : base) b = static_cast<int64_t>(g() % 401) - 200;
    Values v(n, std::vector<int64_t>(m));
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) {
        v[i][j] = base[n < m ? j : i] + static_cast<int64_t>(g() % 3) - 1;
      }
    }
    auto ref = PlainBertsekas(v, 10, {}, 1000, {});
    if (!ref.ok() || ref->phase_iterations.size() < 3) continue;
    const int clean = ref->phase_iterations.back();
    if (clean >= 3 && ref->iterations - clean <= 20) {
      *before = ref->iterations - clean;
      return v;
    }
  }
  return {};
}

class CleanUpCostTest : public testing::TestWithParam<RectCase> {};

// The second clean-up iteration (not the last) against RectangularCleanUpIterationCost.
TEST_P(CleanUpCostTest, OneCleanUpIterationEqualsTheFormula) {
  const RectCase c = GetParam();
  AuctionParams p;
  p.ell = 10;
  int before = 0;
  const Values v = CleanUpInstance(c.n, c.m, 7 * c.parties + 100 * c.n + c.m, &before);
  ASSERT_FALSE(v.empty()) << "no instance with a clean-up of 3 iterations";
  for (int k = 0; k < 16; ++k) {
    if (SkipVariantUnderQemu(k)) continue;
    const RectVariant var = SetRectVariant(k, c, &p);
    const Relay relay = var.relay;
    const RandomnessMode randomness = var.randomness;
    const std::string& name = var.name;
    const CostShape shape = AuctionCostShape(p, c.n, c.m, c.parties, (k & 8) == 0);
    const Counters one = RunCapped(v, c.parties, p, before + 1, relay, randomness);
    const Counters two = RunCapped(v, c.parties, p, before + 2, relay, randomness);
    ASSERT_EQ(one.status.code(), StatusCode::kResourceExhausted) << name << one.status.ToString();
    ASSERT_EQ(two.status.code(), StatusCode::kResourceExhausted) << name << two.status.ToString();
    const RoundCost measured = Minus(two.cost, one.cost);
    const RoundCost formula = RectangularCleanUpIterationCost(shape, relay, p.variants);
    EXPECT_EQ(measured.rounds, formula.rounds) << name;
    EXPECT_EQ(measured.messages, formula.messages) << name;
    EXPECT_EQ(measured.bytes, formula.bytes) << name;
  }
}

// Malicious mode (Security::kMalicious, PRSS): the MACs' reductions and the checks' rounds
// (CheckedRound, Verify) against the engine, for both relays, argmax methods and square
// openings (variant k in [0, 8)); under qemu k = 0 and 7 only.
struct MaliciousVariant {
  Relay relay;
  std::string name;
  RandomnessMode randomness = RandomnessMode::kPrss;
};
// k = 0..7: every relay, argmax method and square opening with PRSS; k = 8, 11, 13, 14: four
// of them with interactive randomness (fleets past 12 computing peers), which cover each
// relay, method and opening twice. Under qemu k = 0, 7 and 13.
constexpr int kMaliciousVariants = 15;
std::optional<MaliciousVariant> SetMaliciousVariant(int k, const std::string& shape,
                                                    AuctionParams* p) {
  const char* scale = std::getenv("PRIVAUCTION_AUCTION_SCALE");
  if (scale != nullptr && std::atof(scale) < 1 && k != 0 && k != 7 && k != 13) {
    return std::nullopt;
  }
  if (k >= 8 && k != 8 && k != 11 && k != 13 && k != 14) return std::nullopt;
  const Relay relay = (k & 1) ? Relay::kKing : Relay::kAllToAll;
  p->variants.argmax = (k & 2) ? ArgmaxMethod::kTournament : ArgmaxMethod::kAllPairs;
  p->variants.squares = (k & 4) ? SquareOpening::kDirect : SquareOpening::kReduced;
  const bool interactive = (k & 8) != 0;
  return MaliciousVariant{relay,
                          shape + " malicious " + VariantsText(relay, p->variants) +
                              (interactive ? " interactive" : " prss"),
                          interactive ? RandomnessMode::kInteractive : RandomnessMode::kPrss};
}

void ExpectEqualCost(const RoundCost& measured, const RoundCost& formula,
                     const std::string& name) {
  EXPECT_EQ(measured.rounds, formula.rounds) << name;
  EXPECT_EQ(measured.messages, formula.messages) << name;
  EXPECT_EQ(measured.bytes, formula.bytes) << name;
}

TEST_P(IterationCostTest, MaliciousIterationEqualsTheFormula) {
  const int N = GetParam().parties, M = GetParam().M;
  for (int reverse_after : {0, 12}) {
    AuctionParams p = SquareParams(reverse_after);
    const Values v = SlowInstance(M, M, p, 3, 1000 * N + M);
    ASSERT_FALSE(v.empty());
    for (int k = 0; k < kMaliciousVariants; ++k) {
      const auto var = SetMaliciousVariant(
          k, "N=" + std::to_string(N) + " M=" + std::to_string(M) + " reverse_after=" +
                 std::to_string(reverse_after), &p);
      if (!var) continue;
      const Counters one =
          RunCapped(v, N, p, 1, var->relay, var->randomness, Security::kMalicious);
      const Counters two =
          RunCapped(v, N, p, 2, var->relay, var->randomness, Security::kMalicious);
      ASSERT_EQ(one.status.code(), StatusCode::kResourceExhausted) << var->name
                                                                   << one.status.ToString();
      ASSERT_EQ(two.status.code(), StatusCode::kResourceExhausted) << var->name;
      const CostShape shape = AuctionCostShape(p, M, M, N, one.prss, Security::kMalicious);
      ASSERT_EQ(one.prss, var->randomness == RandomnessMode::kPrss) << var->name;
      const RoundCost formula = BertsekasIterationCost(shape, var->relay, p.variants);
      ExpectEqualCost(Minus(two.cost, one.cost), formula, var->name);
      // The checks cost something: more than the semi-honest iteration, on every count.
      const RoundCost semi =
          BertsekasIterationCost(AuctionCostShape(p, M, M, N, one.prss), var->relay, p.variants);
      EXPECT_GT(formula.rounds, semi.rounds) << var->name;
      EXPECT_GT(formula.bytes, semi.bytes) << var->name;
    }
  }
}

TEST_P(RectangularCostTest, MaliciousIterationEqualsTheFormula) {
  const RectCase c = GetParam();
  AuctionParams p;
  p.ell = 10;
  const Values v = SlowInstance(c.n, c.m, p, 3, 100 * c.parties + 10 * c.n + c.m);
  ASSERT_FALSE(v.empty());
  for (int k = 0; k < kMaliciousVariants; ++k) {
    const auto var = SetMaliciousVariant(
        k, "N=" + std::to_string(c.parties) + " " + std::to_string(c.n) + "x" +
               std::to_string(c.m), &p);
    if (!var) continue;
    const Counters one =
        RunCapped(v, c.parties, p, 1, var->relay, var->randomness, Security::kMalicious);
    const Counters two =
        RunCapped(v, c.parties, p, 2, var->relay, var->randomness, Security::kMalicious);
    ASSERT_EQ(one.status.code(), StatusCode::kResourceExhausted) << var->name
                                                                 << one.status.ToString();
    ASSERT_EQ(two.status.code(), StatusCode::kResourceExhausted) << var->name;
    const CostShape shape =
        AuctionCostShape(p, c.n, c.m, c.parties, one.prss, Security::kMalicious);
    ASSERT_GT(shape.rows, 0) << var->name;
    ExpectEqualCost(Minus(two.cost, one.cost),
                    BertsekasIterationCost(shape, var->relay, p.variants), var->name);
  }
}

TEST_P(CleanUpCostTest, MaliciousCleanUpIterationEqualsTheFormula) {
  const RectCase c = GetParam();
  AuctionParams p;
  p.ell = 10;
  int before = 0;
  const Values v = CleanUpInstance(c.n, c.m, 7 * c.parties + 100 * c.n + c.m, &before);
  ASSERT_FALSE(v.empty());
  for (int k = 0; k < kMaliciousVariants; ++k) {
    const auto var = SetMaliciousVariant(
        k, "N=" + std::to_string(c.parties) + " " + std::to_string(c.n) + "x" +
               std::to_string(c.m) + " clean-up", &p);
    if (!var) continue;
    const Counters one = RunCapped(v, c.parties, p, before + 1, var->relay,
                                   var->randomness, Security::kMalicious);
    const Counters two = RunCapped(v, c.parties, p, before + 2, var->relay,
                                   var->randomness, Security::kMalicious);
    ASSERT_EQ(one.status.code(), StatusCode::kResourceExhausted) << var->name
                                                                 << one.status.ToString();
    ASSERT_EQ(two.status.code(), StatusCode::kResourceExhausted) << var->name;
    const CostShape shape =
        AuctionCostShape(p, c.n, c.m, c.parties, one.prss, Security::kMalicious);
    ExpectEqualCost(Minus(two.cost, one.cost),
                    RectangularCleanUpIterationCost(shape, var->relay, p.variants), var->name);
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, CleanUpCostTest,
                         testing::Values(RectCase{3, 3, 5}, RectCase{4, 4, 3}, RectCase{5, 3, 6}),
                         [](const testing::TestParamInfo<RectCase>& info) {
                           return "N" + std::to_string(info.param.parties) + "_" +
                                  std::to_string(info.param.n) + "x" +
                                  std::to_string(info.param.m);
                         });

INSTANTIATE_TEST_SUITE_P(Shapes, RectangularCostTest,
                         testing::Values(RectCase{3, 3, 5}, RectCase{4, 4, 3}, RectCase{4, 4, 7},
                                         RectCase{5, 5, 3}, RectCase{5, 3, 6}),
                         [](const testing::TestParamInfo<RectCase>& info) {
                           return "N" + std::to_string(info.param.parties) + "_" +
                                  std::to_string(info.param.n) + "x" +
                                  std::to_string(info.param.m);
                         });

INSTANTIATE_TEST_SUITE_P(Shapes, IterationCostTest,
                         testing::Values(Case{3, 3}, Case{4, 4}, Case{5, 5}, Case{7, 3},
                                         Case{7, 5}),
                         [](const testing::TestParamInfo<Case>& info) {
                           return "N" + std::to_string(info.param.parties) + "_M" +
                                  std::to_string(info.param.M);
                         });

}  // namespace
}  // namespace privauction
