// N parties in one process: multiplication, inner products, openings, random bits,
// comparison, equality, select and argmax, checked against plaintext.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "privauction/argmax.h"
#include "privauction/arith.h"
#include "privauction/comparison.h"
#include "privauction/local_cluster.h"
#include "privauction/testkit/op_harness.h"

namespace privauction {
namespace {

const Field kField = Field::Mersenne127();

using testkit::OpRun;

// Party 0 inputs `values`; every party runs `op` on the shares and opens the result.
OpRun RunOp(int n, const std::vector<int64_t>& values,
            const std::function<Result<Shares>(Engine&, const Shares&)>& op,
            RandomnessMode mode = RandomnessMode::kAuto, uint64_t seed = 7) {
  std::vector<Fp> inputs;
  for (int64_t v : values) inputs.push_back(kField.FromInt(v));
  OpRun run = testkit::RunOp(
      kField, n, inputs, [&](Engine& e, const Shares& s, PartyContext&) { return op(e, s); },
      mode, seed, std::chrono::milliseconds(20000));
  testkit::ExpectAllOk(run);
  return run;
}

std::vector<int64_t> Signed(const OpRun& r, int party = 0) {
  std::vector<int64_t> v;
  for (Fp x : r.opened[party]) v.push_back(static_cast<int64_t>(kField.ToSigned(x)));
  return v;
}

Shares Half(const Shares& s, bool second) {
  const size_t h = s.size() / 2;
  return second ? Shares(s.begin() + h, s.end()) : Shares(s.begin(), s.begin() + h);
}

TEST(Protocols, MulAndInnerProductAllThresholds) {
  for (int n = 3; n <= 7; ++n) {
    std::vector<int64_t> v = {0, 1, -1, 123456789, -987654321, 1LL << 40, 5, 7};
    OpRun r = RunOp(n, v, [](Engine& e, const Shares& s) -> Result<Shares> {
      PA_ASSIGN_OR_RETURN(Shares p, e.Mul(Half(s, false), Half(s, true)));
      PA_ASSIGN_OR_RETURN(Shares ip, InnerProducts(e, {Half(s, false)}, {Half(s, true)}));
      p.push_back(ip[0]);
      return p;
    });
    auto got = Signed(r, n - 1);
    ASSERT_EQ(got.size(), 5u);
    int64_t ip = 0;
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(got[k], v[k] * v[k + 4]) << "n=" << n << " k=" << k;
      ip += v[k] * v[k + 4];
    }
    EXPECT_EQ(got[4], ip);
    // Mul and the inner product each cost exactly one round.
    EXPECT_EQ(r.parties[0].total_stats.rounds, 1u /*setup*/ + 1 /*input*/ + 2 + 1 /*open*/ + 1);
  }
}

TEST(Protocols, RandomBitsAreBitsAndBalanced) {
  for (RandomnessMode mode : {RandomnessMode::kPrss, RandomnessMode::kInteractive}) {
    OpRun r = RunOp(5, {0}, [](Engine& e, const Shares&) { return RandomBits(e, 2000); }, mode);
    int ones = 0;
    for (int64_t b : Signed(r)) {
      ASSERT_TRUE(b == 0 || b == 1);
      ones += static_cast<int>(b);
    }
    // Binomial(2000, 1/2): mean 1000, sd ~22; 6 sd bounds.
    EXPECT_GT(ones, 1000 - 135);
    EXPECT_LT(ones, 1000 + 135);
  }
}

std::vector<int64_t> BoundaryValues(int ell) {
  const int64_t h = int64_t{1} << (ell - 1);
  return {-h, -h + 1, -2, -1, 0, 1, 2, h - 2, h - 1};
}

TEST(Protocols, CompareAndEqualOnBoundaryValues) {
  for (int ell : {8, 32}) {
    const ComparisonParams params{ell, 40};
    std::vector<int64_t> bv = BoundaryValues(ell);
    std::vector<int64_t> a, b;
    for (int64_t x : bv) {
      for (int64_t y : bv) {
        a.push_back(x);
        b.push_back(y);
      }
    }
    std::vector<int64_t> in = a;
    in.insert(in.end(), b.begin(), b.end());
    OpRun r = RunOp(5, in, [&](Engine& e, const Shares& s) -> Result<Shares> {
      PA_ASSIGN_OR_RETURN(Shares lt, LessThan(e, Half(s, false), Half(s, true), params));
      PA_ASSIGN_OR_RETURN(Shares eq, Equal(e, Half(s, false), Half(s, true), params));
      lt.insert(lt.end(), eq.begin(), eq.end());
      return lt;
    });
    auto got = Signed(r, 2);
    for (size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(got[k], a[k] < b[k] ? 1 : 0) << a[k] << " < " << b[k] << " ell=" << ell;
      EXPECT_EQ(got[a.size() + k], a[k] == b[k] ? 1 : 0) << a[k] << " == " << b[k];
    }
  }
}

TEST(Protocols, LessThanZeroAndEqualZeroSingleValues) {
  const ComparisonParams params{32, 40};
  std::vector<int64_t> v = BoundaryValues(32);
  OpRun r = RunOp(3, v, [&](Engine& e, const Shares& s) -> Result<Shares> {
    PA_ASSIGN_OR_RETURN(MaskBatch mb, PrepareLtzMasks(e, s.size(), 32, params.kappa));
    MaskPool pool(std::move(mb));
    PA_ASSIGN_OR_RETURN(Shares ltz, LessThanZero(e, s, 32, pool));
    PA_ASSIGN_OR_RETURN(Shares eqz, EqualZero(e, s, 32, params.kappa));
    ltz.insert(ltz.end(), eqz.begin(), eqz.end());
    return ltz;
  });
  auto got = Signed(r);
  for (size_t k = 0; k < v.size(); ++k) {
    EXPECT_EQ(got[k], v[k] < 0 ? 1 : 0) << v[k];
    EXPECT_EQ(got[v.size() + k], v[k] == 0 ? 1 : 0) << v[k];
  }
}

TEST(Protocols, CompareRandomValuesBothRandomnessModes) {
  std::mt19937_64 gen(99);
  const ComparisonParams params{32, 40};
  std::uniform_int_distribution<int64_t> d(-(int64_t{1} << 31), (int64_t{1} << 31) - 1);
  std::vector<int64_t> a(300), b(300);
  for (size_t k = 0; k < a.size(); ++k) {
    a[k] = d(gen);
    b[k] = k % 5 == 0 ? a[k] : (k % 7 == 0 ? a[k] + 1 : d(gen));
  }
  std::vector<int64_t> in = a;
  in.insert(in.end(), b.begin(), b.end());
  for (RandomnessMode mode : {RandomnessMode::kPrss, RandomnessMode::kInteractive}) {
    OpRun r = RunOp(4, in, [&](Engine& e, const Shares& s) {
      return LessThan(e, Half(s, false), Half(s, true), params);
    }, mode);
    auto got = Signed(r, 3);
    for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(got[k], a[k] < b[k] ? 1 : 0) << k;
  }
}

TEST(Protocols, ComparisonRoundCount) {
  const ComparisonParams params{32, 40};
  OpRun r = RunOp(3, {1, 2}, [&](Engine& e, const Shares& s) {
    return LessThan(e, Half(s, false), Half(s, true), params);
  }, RandomnessMode::kPrss);
  // setup + input + (2 mask rounds + 1 opening + ceil(log2 32) = 5 carry levels) + open + finish
  EXPECT_EQ(r.parties[0].total_stats.rounds, 1u + 1 + 8 + 1 + 1);
}

TEST(Protocols, SelectPicksByBit) {
  std::vector<int64_t> in = {1, 0, 1, 0, 10, 20, 30, 40, -1, -2, -3, -4};
  OpRun r = RunOp(3, in, [](Engine& e, const Shares& s) {
    return Select(e, Shares(s.begin(), s.begin() + 4), Shares(s.begin() + 4, s.begin() + 8),
                  Shares(s.begin() + 8, s.end()));
  });
  EXPECT_EQ(Signed(r), (std::vector<int64_t>{10, -2, 30, -4}));
}

// Plaintext argmax with ties to the lowest index, and the runner-up value.
struct Best {
  int64_t best, second;
  size_t index;
};
Best PlainBest(const std::vector<int64_t>& v, bool is_max, int ell) {
  size_t arg = 0;
  for (size_t j = 1; j < v.size(); ++j) {
    if (is_max ? v[j] > v[arg] : v[j] < v[arg]) arg = j;
  }
  const int64_t h = int64_t{1} << (ell - 1);
  int64_t second = is_max ? -h : h - 1;
  for (size_t j = 0; j < v.size(); ++j) {
    if (j != arg) second = is_max ? std::max(second, v[j]) : std::min(second, v[j]);
  }
  return {v[arg], second, arg};
}

void CheckArgBest(int n, const std::vector<std::vector<int64_t>>& vecs, Extremum kind) {
  const ComparisonParams params{32, 40};
  std::vector<int64_t> flat;
  for (const auto& v : vecs) flat.insert(flat.end(), v.begin(), v.end());
  OpRun r = RunOp(n, flat, [&](Engine& e, const Shares& s) -> Result<Shares> {
    std::vector<Shares> vs;
    size_t off = 0;
    for (const auto& v : vecs) {
      vs.emplace_back(s.begin() + off, s.begin() + off + v.size());
      off += v.size();
    }
    PA_ASSIGN_OR_RETURN(auto res, ArgBestTopTwo(e, vs, kind, params));
    Shares out;
    for (size_t i = 0; i < res.size(); ++i) {
      out.push_back(res[i].best);
      out.push_back(res[i].second);
      out.push_back(res[i].index);
      out.insert(out.end(), res[i].onehot.begin(), res[i].onehot.end());
    }
    return out;
  });
  auto got = Signed(r, n - 1);
  size_t pos = 0;
  for (const auto& v : vecs) {
    Best want = PlainBest(v, kind == Extremum::kMax, 32);
    EXPECT_EQ(got[pos], want.best);
    EXPECT_EQ(got[pos + 1], want.second);
    EXPECT_EQ(got[pos + 2], static_cast<int64_t>(want.index));
    for (size_t j = 0; j < v.size(); ++j) EXPECT_EQ(got[pos + 3 + j], j == want.index ? 1 : 0);
    pos += 3 + v.size();
  }
}

TEST(Protocols, ArgmaxTiesGoToLowestIndex) {
  CheckArgBest(3, {{5, 5, 5}, {1, 7, 7, 2}, {0, 0}, {-3, 4, 4, 4, 4, 4, 4, 4, 4, 4},
                   {9}, {2, 9, 9, 1, 9}},
               Extremum::kMax);
  CheckArgBest(3, {{5, 5, 5}, {1, -7, -7, 2}, {3, 0, 0, 0, 0}}, Extremum::kMin);
}

TEST(Protocols, ArgmaxRandomVectorsManyAtOnce) {
  std::mt19937_64 gen(5);
  std::uniform_int_distribution<int64_t> wide(-(int64_t{1} << 31), (int64_t{1} << 31) - 1);
  std::uniform_int_distribution<int64_t> narrow(-2, 2);
  std::vector<std::vector<int64_t>> vecs;
  for (int i = 0; i < 24; ++i) {
    std::vector<int64_t> v(1 + i % 11);
    for (auto& x : v) x = i % 2 ? wide(gen) : narrow(gen);
    vecs.push_back(v);
  }
  CheckArgBest(5, vecs, Extremum::kMax);
  CheckArgBest(4, vecs, Extremum::kMin);
}

TEST(Protocols, ArgmaxRoundBound) {
  const ComparisonParams params{32, 40};
  std::vector<int64_t> v(10);
  for (int j = 0; j < 10; ++j) v[j] = (j * 37) % 11;
  uint64_t rounds = 0;
  ClusterOptions o;
  o.parties = 3;
  auto r = RunLocalCluster(kField, o, [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    std::vector<size_t> counts(3, 0);
    counts[0] = v.size();
    std::vector<Fp> mine;
    if (e.self() == 0) for (int64_t x : v) mine.push_back(kField.FromInt(x));
    PA_ASSIGN_OR_RETURN(auto in, e.Input(counts, mine));
    ctx.BeginOp();
    PA_ASSIGN_OR_RETURN(auto res, ArgBestTopTwo(e, {in[0]}, Extremum::kMax, params));
    ctx.EndOp();
    return Status::Ok();
  });
  ASSERT_TRUE(r.ok());
  rounds = (*r)[0].op_stats.rounds;
  // ceil(log2 10) = 4 levels, comparison = 8 rounds with its masks: bound 4 * (8 + 1) = 36.
  EXPECT_LE(rounds, 36u);
  EXPECT_EQ(rounds, 2u + 4 * 6 + 1 + 3 * 2);
}

TEST(Protocols, RejectsFieldTooSmallForComparisons) {
  auto small = Field::FromString("2305843009213693951");  // 2^61 - 1
  ASSERT_TRUE(small.ok());
  EXPECT_FALSE(CheckComparisonParams(*small, {32, 40}).ok());
  EXPECT_TRUE(CheckComparisonParams(kField, {32, 40}).ok());
}

}  // namespace
}  // namespace privauction
