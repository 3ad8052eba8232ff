// DeriveValueBits: N parties in one process; the derived bit length against the plaintext rule,
// at the ends of every range, and exactly one value revealed.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "privauction/auction.h"
#include "privauction/local_cluster.h"
#include "privauction/testkit/op_harness.h"
#include "privauction/value_bits.h"

namespace privauction {
namespace {

const Field kField = Field::Mersenne127();

// The least ell >= 2 with every value in [-2^(ell-1), 2^(ell-1)).
int PlainBits(const std::vector<int64_t>& values) {
  for (int ell = 2; ell < 63; ++ell) {
    const int64_t half = int64_t{1} << (ell - 1);
    bool fits = true;
    for (int64_t v : values) fits = fits && v >= -half && v < half;
    if (fits) return ell;
  }
  return 63;
}

// Each value is a row of one: its extent is shared, and the derived range must hold them all.
int Derive(int parties, const std::vector<int64_t>& values, int ceiling, uint64_t seed,
           testkit::OpRun* run_out = nullptr) {
  std::vector<Fp> inputs;
  for (int64_t v : values) inputs.push_back(kField.FromInt(RowExtent({v})));
  testkit::OpRun run = testkit::RunOp(
      kField, parties, inputs,
      [&](Engine& e, const Shares& s, PartyContext&) -> Result<Shares> {
        PA_ASSIGN_OR_RETURN(int ell, DeriveValueBits(e, s, ceiling, 40));
        return Shares{e.field().FromInt(ell)};  // a constant sharing: opens to ell
      },
      RandomnessMode::kAuto, seed);
  testkit::ExpectAllOk(run);
  int ell = -1;
  for (const auto& opened : run.opened) {
    EXPECT_EQ(opened.size(), 1u);
    if (opened.empty()) return -1;
    const int mine = static_cast<int>(kField.ToSigned(opened[0]));
    if (ell >= 0) {
      EXPECT_EQ(mine, ell) << "parties disagree";
    }
    ell = mine;
  }
  if (run_out != nullptr) *run_out = run;
  return ell;
}

TEST(DeriveValueBits, MatchesThePlainRuleAtTheEndsOfEveryRange) {
  std::mt19937_64 g(2412);
  for (int k = 0; k < 40; ++k) {
    const int parties = 3 + static_cast<int>(k % 3);
    const int ceiling = 3 + static_cast<int>(g() % 14);  // 3 .. 16
    const int target = 2 + static_cast<int>(g() % (ceiling - 1));  // 2 .. ceiling
    const int64_t half = int64_t{1} << (target - 1);
    std::vector<int64_t> values(1 + g() % 12);
    for (auto& v : values) v = static_cast<int64_t>(g() % (2 * half)) - half;
    // One value at an end of the target range (the top, or the bottom), so target is tight.
    values[g() % values.size()] = (g() & 1) ? half - 1 : -half;
    const int want = PlainBits(values);
    ASSERT_LE(want, ceiling);
    EXPECT_EQ(Derive(parties, values, ceiling, 100 + k), want)
        << "N=" << parties << " ceiling=" << ceiling << " target=" << target;
  }
}

TEST(DeriveValueBits, RowExtent) {
  EXPECT_EQ(RowExtent({}), 0);
  EXPECT_EQ(RowExtent({0}), 0);
  EXPECT_EQ(RowExtent({-1}), 0);
  EXPECT_EQ(RowExtent({3, -5, 2}), 4);
  EXPECT_EQ(RowExtent({141, 0, 77}), 141);
  EXPECT_EQ(RowExtent({32767, -32768}), 32767);
  // A row fits ell bits exactly when its extent is below 2^(ell-1).
  std::mt19937_64 g(5);
  for (int k = 0; k < 200; ++k) {
    std::vector<int64_t> row(1 + g() % 6);
    for (auto& v : row) v = static_cast<int64_t>(g() % 2001) - 1000;
    const int want = PlainBits(row);
    EXPECT_LT(RowExtent(row), int64_t{1} << (want - 1));
    if (want > 2) {
      EXPECT_GE(RowExtent(row), int64_t{1} << (want - 2));
    }
  }
}

TEST(DeriveValueBits, EdgeCases) {
  EXPECT_EQ(Derive(3, {0}, 16, 1), 2);
  EXPECT_EQ(Derive(3, {1, -2}, 16, 2), 2);
  EXPECT_EQ(Derive(3, {2}, 16, 3), 3);
  EXPECT_EQ(Derive(3, {-3}, 16, 4), 3);
  EXPECT_EQ(Derive(3, {32767, -32768}, 16, 5), 16);
  EXPECT_EQ(Derive(3, {141, 0, 77}, 16, 6), 9);  // ride-share distances
  EXPECT_EQ(Derive(3, {1}, 2, 7), 2);              // a ceiling of 2: nothing computed
}

TEST(DeriveValueBits, RevealsExactlyOneValue) {
  testkit::OpRun run;
  ASSERT_EQ(Derive(5, {3, 100, -7, 64}, 12, 9, &run), 8);
  for (const PartyOutcome& p : run.parties) {
    int value_bits = 0, other = 0;
    for (const RevealRecord& r : p.reveals) {
      if (r.label == "value_bits") {
        ++value_bits;
        EXPECT_EQ(r.count, 1u);
      } else if (r.label != "test-result") {
        ++other;
      }
    }
    EXPECT_EQ(value_bits, 1);
    EXPECT_EQ(other, 0);
  }
}

struct AuctionRun {
  std::vector<AuctionOutcome> out;
  std::vector<std::vector<RevealRecord>> reveals;
};

AuctionRun Auction(const std::vector<std::vector<int64_t>>& v, const AuctionParams& p) {
  const int n = static_cast<int>(v.size()), m = static_cast<int>(v[0].size());
  ClusterOptions o;
  o.parties = std::max(n, 3);
  AuctionRun run;
  run.out.resize(o.parties);
  auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    const std::vector<int64_t> row = e.self() < n ? v[e.self()] : std::vector<int64_t>{};
    PA_ASSIGN_OR_RETURN(run.out[e.self()], RunAuction(e, AuctionShape{n, m}, p, row));
    return Status::Ok();
  });
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  if (r.ok()) {
    for (const PartyOutcome& po : *r) {
      EXPECT_TRUE(po.status.ok()) << po.status.ToString();
      run.reveals.push_back(po.reveals);
    }
  }
  return run;
}

// An auction with a derived range makes exactly the decisions of one run at that range, and
// reveals the range once; at a range of 16 bits it would take more iterations.
TEST(DeriveValueBits, AnAuctionAtTheDerivedRangeEqualsOneAtThatRange) {
  std::mt19937_64 g(77);
  for (const auto& [n, m] : std::vector<std::pair<int, int>>{{3, 3}, {4, 4}, {3, 5}, {5, 3}}) {
    std::vector<std::vector<int64_t>> v(n, std::vector<int64_t>(m));
    for (auto& row : v) {
      for (auto& x : row) x = static_cast<int64_t>(g() % 142);
    }
    AuctionParams derived;
    derived.ell = 16;
    derived.derive_ell = true;
    AuctionParams exact;
    exact.ell = PlainBits({v[0].begin(), v[0].end()});
    for (const auto& row : v) exact.ell = std::max(exact.ell, PlainBits(row));
    const AuctionRun a = Auction(v, derived);
    const AuctionRun b = Auction(v, exact);
    ASSERT_EQ(a.out.size(), b.out.size());
    for (size_t k = 0; k < a.out.size(); ++k) {
      EXPECT_EQ(a.out[k].task, b.out[k].task) << n << "x" << m << " party " << k;
      EXPECT_EQ(a.out[k].iterations, b.out[k].iterations) << n << "x" << m;
      EXPECT_EQ(a.out[k].value_bits, exact.ell) << n << "x" << m;
      EXPECT_EQ(b.out[k].value_bits, exact.ell) << n << "x" << m;
    }
    for (const auto& log : a.reveals) {
      int value_bits = 0;
      for (const RevealRecord& r : log) value_bits += r.label == "value_bits";
      EXPECT_EQ(value_bits, 1);
    }
    for (const auto& log : b.reveals) {
      for (const RevealRecord& r : log) EXPECT_NE(r.label, "value_bits");
    }
  }
  AuctionParams bad;
  bad.derive_ell = true;
  bad.epsilon_scaled = {4, 1};
  ClusterOptions o;
  o.parties = 3;
  auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
    return RunAuction(ctx.engine(), AuctionShape{3, 3}, bad, {1, 2, 3}).status();
  });
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)[0].status.message(), "a derived value range needs the default epsilon schedule");
}

}  // namespace
}  // namespace privauction
