// Secure determinants, the Schwartz-Zippel match test and the zero tests, run on N parties in
// one process and checked against plaintext; also the reveal log and the round counts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <tuple>
#include <numeric>
#include <random>

#include "privauction/determinant.h"
#include "privauction/local_cluster.h"
#include "privauction/testkit/op_harness.h"

namespace privauction {
namespace {

const Field kField = Field::Mersenne127();
using Matrix = std::vector<std::vector<Fp>>;

// Plaintext determinant over GF(p): Gaussian elimination with row swaps, written independently of
// PublicDeterminant (eliminates by scaling both rows, then divides the scalings out).
Fp PlainDet(const Field& f, Matrix a) {
  const size_t n = a.size();
  Fp num = f.One(), den = f.One();
  for (size_t c = 0; c < n; ++c) {
    size_t piv = n;
    for (size_t r = c; r < n; ++r) {
      if (!(a[r][c] == f.Zero())) {
        piv = r;
        break;
      }
    }
    if (piv == n) return f.Zero();
    if (piv != c) {
      std::swap(a[piv], a[c]);
      num = f.Neg(num);
    }
    for (size_t r = c + 1; r < n; ++r) {
      // row_r <- pivot * row_r - a[r][c] * row_c  (multiplies det by pivot)
      const Fp pv = a[c][c], lead = a[r][c];
      for (size_t k = 0; k < n; ++k) a[r][k] = f.Sub(f.Mul(pv, a[r][k]), f.Mul(lead, a[c][k]));
      den = f.Mul(den, pv);
    }
  }
  for (size_t c = 0; c < n; ++c) num = f.Mul(num, a[c][c]);
  return f.Mul(num, f.Inv(den));
}

Fp RandomElement(const Field& f, std::mt19937_64& gen) {
  const u128 v = (static_cast<u128>(gen()) << 64) | gen();
  return f.FromU128(v);
}

Matrix RandomMatrix(const Field& f, size_t m, std::mt19937_64& gen) {
  Matrix a(m, std::vector<Fp>(m));
  for (auto& row : a) {
    for (auto& v : row) v = RandomElement(f, gen);
  }
  return a;
}

using RunResult = testkit::OpRun;
using testkit::ExpectAllOk;

RunResult RunParties(const Field& field, int n, const std::vector<Fp>& inputs, const testkit::Op& op,
                     RandomnessMode mode = RandomnessMode::kAuto, uint64_t seed = 11) {
  return testkit::RunOp(field, n, inputs, op, mode, seed);
}

std::vector<Fp> Flatten(const std::vector<Matrix>& ms) {
  std::vector<Fp> v;
  for (const auto& m : ms) {
    for (const auto& row : m) v.insert(v.end(), row.begin(), row.end());
  }
  return v;
}

std::vector<ShareMatrix> Unflatten(const Shares& s, size_t count, size_t m, size_t offset = 0) {
  std::vector<ShareMatrix> out(count, ShareMatrix(m, Shares(m)));
  for (size_t b = 0; b < count; ++b) {
    for (size_t i = 0; i < m; ++i) {
      for (size_t j = 0; j < m; ++j) out[b][i][j] = s[offset + (b * m + i) * m + j];
    }
  }
  return out;
}

// Only the test's own opening may appear in the reveal log.
void ExpectOnlyTestReveal(const RunResult& r, uint64_t count) {
  for (const auto& p : r.parties) {
    ASSERT_EQ(p.reveals.size(), 1u);
    EXPECT_EQ(p.reveals[0].label, "test-result");
    EXPECT_EQ(p.reveals[0].to, -1);
    EXPECT_EQ(p.reveals[0].count, count);
  }
}

// Random matrices and every kind of singular matrix, plus structured nonsingular ones.
std::vector<Matrix> TestMatrices(const Field& f, size_t m, std::mt19937_64& gen,
                                 std::vector<bool>* singular) {
  std::vector<Matrix> ms;
  auto add = [&](Matrix a, bool sing) {
    ms.push_back(std::move(a));
    singular->push_back(sing);
  };
  for (int k = 0; k < 3; ++k) add(RandomMatrix(f, m, gen), false);
  {  // rank deficient: the last row is a combination of two others (or zero for m = 1)
    Matrix a = RandomMatrix(f, m, gen);
    const Fp al = RandomElement(f, gen), be = RandomElement(f, gen);
    for (size_t j = 0; j < m; ++j) {
      a[m - 1][j] = m >= 3   ? f.Add(f.Mul(al, a[0][j]), f.Mul(be, a[1][j]))
                    : m == 2 ? f.Mul(al, a[0][j])
                             : f.Zero();
    }
    add(a, true);
  }
  {  // rank 1 (outer product)
    Matrix a(m, std::vector<Fp>(m));
    std::vector<Fp> u(m), v(m);
    for (auto& x : u) x = RandomElement(f, gen);
    for (auto& x : v) x = RandomElement(f, gen);
    for (size_t i = 0; i < m; ++i) {
      for (size_t j = 0; j < m; ++j) a[i][j] = f.Mul(u[i], v[j]);
    }
    add(a, m > 1);
  }
  {  // a zero row
    Matrix a = RandomMatrix(f, m, gen);
    a[m / 2].assign(m, f.Zero());
    add(a, true);
  }
  if (m >= 2) {  // duplicated rows
    Matrix a = RandomMatrix(f, m, gen);
    a[m - 1] = a[0];
    add(a, true);
  }
  add(Matrix(m, std::vector<Fp>(m, f.Zero())), true);  // all zero
  {  // permutation-supported, random nonzero entries
    std::vector<size_t> perm(m);
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), gen);
    Matrix a(m, std::vector<Fp>(m, f.Zero()));
    for (size_t i = 0; i < m; ++i) {
      Fp v = RandomElement(f, gen);
      if (v == f.Zero()) v = f.One();
      a[i][perm[i]] = v;
    }
    add(a, false);
  }
  {  // identity and a 0/1 permutation matrix (odd permutation for m >= 2)
    Matrix id(m, std::vector<Fp>(m, f.Zero()));
    for (size_t i = 0; i < m; ++i) id[i][i] = f.One();
    add(id, false);
    Matrix sw = id;
    if (m >= 2) std::swap(sw[0], sw[1]);
    add(sw, false);
  }
  return ms;
}

TEST(SecureDeterminants, MatchPlaintextForRandomAndSingularMatrices) {
  std::mt19937_64 gen(2024);
  for (int n : {3, 5}) {
    for (size_t m = 1; m <= 8; ++m) {
      std::vector<bool> singular;
      const std::vector<Matrix> ms = TestMatrices(kField, m, gen, &singular);
      const size_t count = ms.size();
      RunResult r = RunParties(kField, n, Flatten(ms), [&](Engine& e, const Shares& s, PartyContext& ctx) {
        ctx.BeginOp();
        auto d = SecureDeterminants(e, Unflatten(s, count, m));
        ctx.EndOp();
        return d;
      });
      ExpectAllOk(r);
      for (int party = 0; party < n; ++party) {
        ASSERT_EQ(r.opened[party].size(), count) << "n=" << n << " m=" << m;
        for (size_t b = 0; b < count; ++b) {
          const Fp want = PlainDet(kField, ms[b]);
          EXPECT_EQ(r.opened[party][b], want) << "n=" << n << " m=" << m << " matrix " << b;
          EXPECT_EQ(want == kField.Zero(), static_cast<bool>(singular[b])) << "m=" << m << " " << b;
        }
      }
      // 0 rounds for m = 1 (the entry itself); 3 for 2 <= m <= 8: reshare R = LU, reshare
      // R (X - lambda I), one masked opening; the product tree (depth <= 3) rides along.
      for (const auto& p : r.parties) {
        EXPECT_EQ(p.op_stats.rounds, m == 1 ? 0u : 3u) << "m=" << m;
        EXPECT_EQ(p.op_stats.rounds, static_cast<uint64_t>(DeterminantRounds(m)));
      }
      ExpectOnlyTestReveal(r, count);
    }
  }
}

TEST(SecureDeterminants, DeepTreeLargeBatchAndInteractiveRandomness) {
  std::mt19937_64 gen(7);
  struct Case {
    size_t m;
    size_t count;
    RandomnessMode mode;
    uint64_t rounds;
  };
  // m = 16: the tree over 16 diagonal inverses has depth 4, one round more than the 3 it can
  // share; interactive randomness adds one round for the single Random call.
  for (const Case& c : {Case{16, 2, RandomnessMode::kPrss, 4}, Case{5, 1, RandomnessMode::kPrss, 3},
                        Case{5, 24, RandomnessMode::kPrss, 3},
                        Case{4, 3, RandomnessMode::kInteractive, 4}}) {
    std::vector<Matrix> ms;
    for (size_t b = 0; b < c.count; ++b) ms.push_back(RandomMatrix(kField, c.m, gen));
    ms.back()[1] = ms.back()[0];  // one singular matrix in every batch
    RunResult r = RunParties(kField, 3, Flatten(ms), [&](Engine& e, const Shares& s, PartyContext& ctx) {
      ctx.BeginOp();
      auto d = SecureDeterminants(e, Unflatten(s, c.count, c.m));
      ctx.EndOp();
      return d;
    }, c.mode);
    ExpectAllOk(r);
    ASSERT_EQ(r.opened[1].size(), c.count);
    for (size_t b = 0; b < c.count; ++b) EXPECT_EQ(r.opened[1][b], PlainDet(kField, ms[b]));
    EXPECT_EQ(r.opened[1].back(), kField.Zero());
    for (const auto& p : r.parties) EXPECT_EQ(p.op_stats.rounds, c.rounds) << "m=" << c.m;
  }
}

TEST(SecureDeterminants, ScaledDeterminantsFoldTheScaleIntoTheTree) {
  std::mt19937_64 gen(5);
  // Rounds: m = 1: one Mul; m = 3, 4: 3 (tree width m + 1 <= 8); m = 8: width 9, depth 4.
  for (auto [m, rounds] : std::vector<std::pair<size_t, uint64_t>>{{1, 1}, {3, 3}, {4, 3}, {8, 4}}) {
    std::vector<bool> singular;
    const std::vector<Matrix> ms = TestMatrices(kField, m, gen, &singular);
    const size_t count = ms.size();
    std::vector<Fp> in = Flatten(ms);
    std::vector<Fp> scales(count);
    for (size_t b = 0; b < count; ++b) scales[b] = b == 2 ? kField.Zero() : RandomElement(kField, gen);
    in.insert(in.end(), scales.begin(), scales.end());
    RunResult r = RunParties(kField, 3, in, [&](Engine& e, const Shares& s, PartyContext& ctx) {
      const Shares sc(s.end() - static_cast<std::ptrdiff_t>(count), s.end());
      ctx.BeginOp();
      auto d = SecureScaledDeterminants(e, Unflatten(s, count, m), sc);
      ctx.EndOp();
      return d;
    });
    ExpectAllOk(r);
    ASSERT_EQ(r.opened[0].size(), count);
    for (size_t b = 0; b < count; ++b) {
      EXPECT_EQ(r.opened[0][b], kField.Mul(scales[b], PlainDet(kField, ms[b]))) << m << " " << b;
    }
    for (const auto& p : r.parties) {
      EXPECT_EQ(p.op_stats.rounds, rounds) << "m=" << m;
      EXPECT_EQ(p.op_stats.rounds, static_cast<uint64_t>(ScaledDeterminantRounds(m)));
    }
  }
}

TEST(SecureDeterminants, RareFailuresOnATinyFieldAreAgreedInternalErrors) {
  // Over GF(127) the negligible events (an eigenvalue hit, a zero diagonal entry, equal
  // points) become likely: each run either succeeds with the right value or fails with the same
  // Internal status on every party, at the same step (no hang, no partial result).
  auto f = Field::FromModulus(127);
  ASSERT_TRUE(f.ok());
  std::mt19937_64 gen(3);
  int successes = 0, failures = 0;
  for (uint64_t seed = 1; seed <= 16; ++seed) {
    std::vector<Matrix> ms = {RandomMatrix(*f, 3, gen), RandomMatrix(*f, 3, gen)};
    ms[1][2] = ms[1][0];
    RunResult r = RunParties(*f, 3, Flatten(ms), [&](Engine& e, const Shares& s, PartyContext&) {
      return SecureDeterminants(e, Unflatten(s, 2, 3));
    }, RandomnessMode::kAuto, seed);
    ASSERT_EQ(r.parties.size(), 3u);
    const Status& s0 = r.parties[0].status;
    for (const auto& p : r.parties) {
      EXPECT_EQ(p.status.code(), s0.code());
      EXPECT_EQ(p.status.message(), s0.message());
    }
    if (s0.ok()) {
      ++successes;
      EXPECT_EQ(r.opened[2][0], PlainDet(*f, ms[0]));
      EXPECT_EQ(r.opened[2][1], f->Zero());
    } else {
      ++failures;
      EXPECT_EQ(s0.code(), StatusCode::kInternal) << s0.ToString();
    }
  }
  EXPECT_GT(successes, 0);
  EXPECT_GT(failures, 0);  // the failure path was exercised
}

TEST(SecureDeterminants, RejectsMalformedInput) {
  RunResult r = RunParties(kField, 3, {}, [&](Engine& e, const Shares&, PartyContext&) -> Result<Shares> {
    const Shares row2(2, kField.One()), row3(3, kField.One());
    EXPECT_EQ(SecureDeterminants(e, {ShareMatrix{row2, row3}}).status().code(),
              StatusCode::kInvalidArgument);
    EXPECT_EQ(SecureDeterminants(e, {ShareMatrix{row2, row2}, ShareMatrix{row3, row3, row3}})
                  .status()
                  .code(),
              StatusCode::kInvalidArgument);
    EXPECT_EQ(SecureScaledDeterminants(e, {ShareMatrix{row2, row2}}, {}).status().code(),
              StatusCode::kInvalidArgument);
    EXPECT_EQ(SchwartzZippelCombined(e, ShareMatrix{row2, row2}, SzOptions{0, false}).status().code(),
              StatusCode::kInvalidArgument);
    EXPECT_EQ(SchwartzZippelCombined(e, ShareMatrix{}, SzOptions{}).status().code(),
              StatusCode::kInvalidArgument);
    auto empty = SecureDeterminants(e, {});
    EXPECT_TRUE(empty.ok() && empty->empty());
    auto zero_size = SecureDeterminants(e, {ShareMatrix{}});  // det of the 0 x 0 matrix is 1
    EXPECT_TRUE(zero_size.ok() && zero_size->size() == 1 && (*zero_size)[0] == kField.One());
    EXPECT_EQ(e.stats().rounds, 2u);  // setup + input: nothing above communicated
    return Shares{};
  });
  ExpectAllOk(r);
}

std::vector<Fp> ZeroTestValues(const Field& f, std::mt19937_64& gen) {
  std::vector<Fp> v = {f.Zero(), f.One(), f.FromInt(-1), f.Zero(), f.FromInt(2),
                       f.PowerOfTwo(f.bits() - 1), f.Zero()};
  for (int k = 0; k < 6; ++k) v.push_back(RandomElement(f, gen));
  return v;
}

TEST(ZeroTests, OpenIsNonzeroRevealsExactlyTheBitsUnderItsLabel) {
  std::mt19937_64 gen(17);
  const std::vector<Fp> v = ZeroTestValues(kField, gen);
  for (int n : {3, 5}) {
    std::vector<std::vector<bool>> got(n);
    RunResult r = RunParties(kField, n, v, [&](Engine& e, const Shares& s, PartyContext& ctx) -> Result<Shares> {
      ctx.BeginOp();
      PA_ASSIGN_OR_RETURN(got[e.self()], OpenIsNonzero(e, s, "match"));
      ctx.EndOp();
      return Shares{};
    });
    ExpectAllOk(r);
    for (int party = 0; party < n; ++party) {
      ASSERT_EQ(got[party].size(), v.size());
      for (size_t k = 0; k < v.size(); ++k) EXPECT_EQ(got[party][k], !(v[k] == kField.Zero())) << k;
      const auto& p = r.parties[party];
      ASSERT_EQ(p.reveals.size(), 1u);
      EXPECT_EQ(p.reveals[0].label, "match");
      EXPECT_EQ(p.reveals[0].to, -1);
      EXPECT_EQ(p.reveals[0].count, v.size());
      EXPECT_EQ(p.op_stats.rounds, 2u);  // Mul by random r, Open
    }
  }
}

TEST(ZeroTests, IsNonzeroSharedOnBoundaryAndRandomValues) {
  std::mt19937_64 gen(23);
  auto f61 = Field::FromString("2305843009213693951");  // 2^61 - 1
  ASSERT_TRUE(f61.ok());
  struct Case {
    const Field* field;
    int n;
    RandomnessMode mode;
    uint64_t rounds;
  };
  // Rounds: reshare r^2, open r^2, open x + r, open h + r', ceil(log2 7) = 3 (resp. ceil(log2 6))
  // tree levels: 7; interactive randomness adds one.
  for (const Case& c : {Case{&kField, 3, RandomnessMode::kPrss, 7}, Case{&kField, 5, RandomnessMode::kPrss, 7},
                        Case{&kField, 3, RandomnessMode::kInteractive, 8},
                        Case{&*f61, 3, RandomnessMode::kPrss, 7}}) {
    const Field& f = *c.field;
    const std::vector<Fp> v = ZeroTestValues(f, gen);
    RunResult r = RunParties(f, c.n, v, [&](Engine& e, const Shares& s, PartyContext& ctx) {
      ctx.BeginOp();
      auto out = IsNonzeroShared(e, s, 40);
      ctx.EndOp();
      return out;
    }, c.mode);
    ExpectAllOk(r);
    ASSERT_EQ(r.opened[0].size(), v.size());
    for (size_t k = 0; k < v.size(); ++k) {
      EXPECT_EQ(r.opened[0][k], v[k] == f.Zero() ? f.Zero() : f.One()) << "k=" << k;
    }
    for (const auto& p : r.parties) {
      EXPECT_EQ(p.op_stats.rounds, c.rounds);
      EXPECT_EQ(p.op_stats.rounds, IsNonzeroSharedRounds(f) + (c.mode == RandomnessMode::kInteractive ? 1u : 0u));
    }
    ExpectOnlyTestReveal(r, v.size());
  }
}

TEST(ZeroTests, IsNonzeroSharedRejectsFieldsItCannotMask) {
  // 2^13 - 1: too small for a 40-bit statistical mask. A 62-bit prime near 3 * 2^60: a mask of
  // bits(p) random bits would be far from uniform mod p.
  std::vector<Field> fields = {*Field::FromModulus(8191)};
  for (u128 c = (static_cast<u128>(3) << 60) + 3;; c += 4) {
    auto f = Field::FromModulus(c);
    if (f.ok()) {
      fields.push_back(*f);
      break;
    }
  }
  for (const Field& f : fields) {
    RunResult r = RunParties(f, 3, {f.One()}, [&](Engine& e, const Shares& s, PartyContext&) -> Result<Shares> {
      EXPECT_EQ(IsNonzeroShared(e, s, 40).status().code(), StatusCode::kFailedPrecondition);
      return Shares{};
    });
    ExpectAllOk(r);
  }
}

TEST(ZeroTests, IsNonzeroSharedUsesTheGivenKappa) {
  // p = 2^89 - 1: a 40-bit second mask fits (7 + 40 + slack + 1 bits), an 85-bit one does not
  // (CheckMaskBound: InvalidArgument).
  // The kappa used to be fixed at 40 whatever the session's was.
  const Field f = *Field::FromModulus((static_cast<u128>(1) << 89) - 1);
  RunResult r = RunParties(f, 3, {f.Zero(), f.One()},
                           [&](Engine& e, const Shares& s, PartyContext&) -> Result<Shares> {
    EXPECT_EQ(IsNonzeroShared(e, s, 85).status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(IsNonzeroShared(e, s, 0).status().code(), StatusCode::kInvalidArgument);
    return IsNonzeroShared(e, s, 40);
  });
  ExpectAllOk(r);
  ASSERT_EQ(r.opened[0].size(), 2u);
  EXPECT_EQ(r.opened[0][0], f.Zero());
  EXPECT_EQ(r.opened[0][1], f.One());
}

// One-hot-row 0/1 matrices: permutations and non-permutations.
std::vector<Matrix> OneHotMatrices(size_t m, std::mt19937_64& gen, std::vector<bool>* is_perm) {
  std::vector<Matrix> out;
  auto from_cols = [&](const std::vector<size_t>& col) {
    Matrix a(m, std::vector<Fp>(m, kField.Zero()));
    for (size_t i = 0; i < m; ++i) a[i][col[i]] = kField.One();
    std::vector<size_t> sorted = col;
    std::sort(sorted.begin(), sorted.end());
    out.push_back(a);
    is_perm->push_back(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end());
  };
  std::vector<size_t> perm(m);
  std::iota(perm.begin(), perm.end(), 0);
  from_cols(perm);
  for (int k = 0; k < 2; ++k) {
    std::shuffle(perm.begin(), perm.end(), gen);
    from_cols(perm);
  }
  if (m >= 2) {
    std::vector<size_t> col = perm;  // one collision
    col[m - 1] = col[0];
    from_cols(col);
    from_cols(std::vector<size_t>(m, m - 1));  // everybody on the last column
    std::uniform_int_distribution<size_t> d(0, m - 1);
    for (int k = 0; k < 2; ++k) {  // random one-hot rows (a permutation only by chance)
      std::vector<size_t> c(m);
      for (auto& x : c) x = d(gen);
      from_cols(c);
    }
  }
  return out;
}

TEST(SchwartzZippel, NonzeroIffPermutation) {
  std::mt19937_64 gen(31);
  for (int n : {3, 5}) {
    for (size_t m : {1, 2, 3, 5, 8}) {
      if (n == 5 && m != 3 && m != 8) continue;  // keep the five-party runs few
      for (bool full : {false, true}) {
        for (int trials : {1, 3}) {
          std::vector<bool> is_perm;
          const std::vector<Matrix> as = OneHotMatrices(m, gen, &is_perm);
          const SzOptions o{trials, full};
          RunResult r = RunParties(kField, n, Flatten(as), [&](Engine& e, const Shares& s, PartyContext& ctx) {
            ctx.BeginOp();
            auto out = SchwartzZippelCombinedBatch(e, Unflatten(s, as.size(), m), o);
            ctx.EndOp();
            return out;
          });
          ExpectAllOk(r);
          ASSERT_EQ(r.opened[0].size(), as.size());
          for (size_t k = 0; k < as.size(); ++k) {
            EXPECT_EQ(!(r.opened[0][k] == kField.Zero()), static_cast<bool>(is_perm[k]))
                << "n=" << n << " m=" << m << " full=" << full << " trials=" << trials << " k=" << k;
          }
          // full entries: 3 rounds (entries multiply in with R = LU); small entries: 4 (the
          // square trick's opening); a tree of width m (+1 for rho) deeper than that adds rounds.
          const uint64_t want = m == 8 && trials == 3 ? 4u : (full ? 3u : 4u);
          for (const auto& p : r.parties) {
            EXPECT_EQ(p.op_stats.rounds, want) << "m=" << m << " full=" << full << " trials=" << trials;
            EXPECT_EQ(p.op_stats.rounds, static_cast<uint64_t>(SchwartzZippelRounds(m, o)));
          }
          ExpectOnlyTestReveal(r, as.size());
        }
      }
    }
  }
}

TEST(SchwartzZippel, TinyFieldExercisesTheSquareTrickRedo) {
  // Over GF(127) a zero square (r = 0) in the small entries' bits is likely: the bit is redone
  // with fresh randomness (extra rounds, input-independent) and the answer stays right. Small
  // entries in [1, 8] and trials = 1 make det X = +-prod x nonzero mod 127 for a permutation.
  auto f = Field::FromModulus(127);
  ASSERT_TRUE(f.ok());
  std::mt19937_64 gen(43);
  const size_t m = 3;
  std::vector<bool> is_perm;
  const std::vector<Matrix> as = OneHotMatrices(m, gen, &is_perm);
  std::vector<Fp> in;
  for (const Fp& v : Flatten(as)) in.push_back(f->FromU128(v.v));
  const SzOptions o{1, false};
  int successes = 0, redone = 0;
  for (uint64_t seed = 1; seed <= 24; ++seed) {
    RunResult r = RunParties(*f, 3, in, [&](Engine& e, const Shares& s, PartyContext& ctx) {
      ctx.BeginOp();
      auto out = SchwartzZippelCombinedBatch(e, Unflatten(s, as.size(), m), o);
      ctx.EndOp();
      return out;
    }, RandomnessMode::kAuto, seed);
    const Status& s0 = r.parties[0].status;
    for (const auto& p : r.parties) EXPECT_EQ(p.status.code(), s0.code());
    if (!s0.ok()) {
      EXPECT_EQ(s0.code(), StatusCode::kInternal) << s0.ToString();
      continue;
    }
    ++successes;
    if (r.parties[0].op_stats.rounds > static_cast<uint64_t>(SchwartzZippelRounds(m, o))) ++redone;
    for (size_t k = 0; k < as.size(); ++k) {
      EXPECT_EQ(!(r.opened[0][k] == f->Zero()), static_cast<bool>(is_perm[k])) << seed << " " << k;
    }
  }
  EXPECT_GT(successes, 0);
  EXPECT_GT(redone, 0);  // the redo path ran (and gave right answers)
}

TEST(SchwartzZippel, MatchBitPipelineLogsOnlyTheMatchReveal) {
  // SecureDeterminants, SchwartzZippelCombined and IsNonzeroShared log no reveal; the match bit
  // opened with OpenIsNonzero is the one record.
  std::mt19937_64 gen(37);
  const size_t m = 4;
  std::vector<bool> is_perm;
  std::vector<Matrix> as = OneHotMatrices(m, gen, &is_perm);
  as.resize(4);  // perm, perm, perm, collision
  is_perm.resize(4);
  for (bool full : {false, true}) {
    std::vector<std::vector<bool>> match(3);
    RunResult r = RunParties(kField, 3, Flatten(as), [&](Engine& e, const Shares& s, PartyContext&) -> Result<Shares> {
      const auto mats = Unflatten(s, as.size(), m);
      Shares combined;
      for (const auto& a : mats) {
        PA_ASSIGN_OR_RETURN(Fp v, SchwartzZippelCombined(e, a, SzOptions{2, full}));
        combined.push_back(v);
      }
      PA_ASSIGN_OR_RETURN(Shares dets, SecureDeterminants(e, mats));
      PA_ASSIGN_OR_RETURN(Shares shared_bits, IsNonzeroShared(e, combined, 40));
      EXPECT_TRUE(e.reveals().empty());
      PA_ASSIGN_OR_RETURN(match[e.self()], OpenIsNonzero(e, combined, "match"));
      EXPECT_EQ(e.reveals().size(), 1u);
      shared_bits.insert(shared_bits.end(), dets.begin(), dets.end());
      return shared_bits;
    });
    ExpectAllOk(r);
    for (int party = 0; party < 3; ++party) {
      ASSERT_EQ(match[party].size(), as.size());
      ASSERT_EQ(r.opened[party].size(), 2 * as.size());
      for (size_t k = 0; k < as.size(); ++k) {
        EXPECT_EQ(match[party][k], static_cast<bool>(is_perm[k])) << k;
        EXPECT_EQ(r.opened[party][k], is_perm[k] ? kField.One() : kField.Zero()) << k;
        EXPECT_EQ(r.opened[party][as.size() + k], PlainDet(kField, as[k])) << k;
      }
      const auto& rev = r.parties[party].reveals;
      ASSERT_EQ(rev.size(), 2u);
      EXPECT_EQ(rev[0].label, "match");
      EXPECT_EQ(rev[0].to, -1);
      EXPECT_EQ(rev[0].count, as.size());
      EXPECT_EQ(rev[1].label, "test-result");
    }
  }
}

// Malicious mode (Security::kMalicious): the determinants, the Schwartz-Zippel test and the
// shared zero test make every product with ProductSums, so Verify covers them; an honest run
// gives the same answers as in semi-honest mode.
ClusterOptions MaliciousOptions(int n, Relay relay) {
  ClusterOptions o;
  o.parties = n;
  o.seed = 5;
  o.engine.security = Security::kMalicious;
  o.engine.relay = relay;
  o.engine.receive_timeout = std::chrono::milliseconds(20000);
  o.engine.abort_grace = std::chrono::milliseconds(20);
  return o;
}

// SZ (small entries, two trials; full-field entries, one), its shared zero test, and the
// determinants, of `as`: opened as [SZ small..., SZ full..., nonzero..., det...].
testkit::Op DeterminantPipeline(const std::vector<Matrix>& as, size_t m) {
  return [&as, m](Engine& e, const Shares& s, PartyContext&) -> Result<Shares> {
    const auto mats = Unflatten(s, as.size(), m);
    PA_ASSIGN_OR_RETURN(Shares out, SchwartzZippelCombinedBatch(e, mats, SzOptions{2, false}));
    PA_ASSIGN_OR_RETURN(Shares full, SchwartzZippelCombinedBatch(e, mats, SzOptions{1, true}));
    PA_ASSIGN_OR_RETURN(Shares nonzero, IsNonzeroShared(e, out, 40));
    PA_ASSIGN_OR_RETURN(Shares dets, SecureDeterminants(e, mats));
    out.insert(out.end(), full.begin(), full.end());
    out.insert(out.end(), nonzero.begin(), nonzero.end());
    out.insert(out.end(), dets.begin(), dets.end());
    return out;
  };
}

// Whether `opened` is the pipeline's right answer for `as`.
bool PipelineIsRight(const std::vector<Matrix>& as, const std::vector<bool>& is_perm,
                     const std::vector<Fp>& opened) {
  const size_t k = as.size();
  if (opened.size() != 4 * k) return false;
  for (size_t b = 0; b < k; ++b) {
    if ((opened[b] == kField.Zero()) == is_perm[b]) return false;
    if ((opened[k + b] == kField.Zero()) == is_perm[b]) return false;
    if (!(opened[2 * k + b] == (is_perm[b] ? kField.One() : kField.Zero()))) return false;
    if (!(opened[3 * k + b] == PlainDet(kField, as[b]))) return false;
  }
  return true;
}

TEST(MaliciousDeterminants, HonestRunsAreRightAndEveryProductIsVerified) {
  std::mt19937_64 gen(53);
  for (int n : {3, 5}) {
    for (size_t m : {2, 3, 5}) {
      if (n == 5 && m != 3) continue;
      std::vector<bool> is_perm;
      const std::vector<Matrix> as = OneHotMatrices(m, gen, &is_perm);
      for (Relay relay : {Relay::kAllToAll, Relay::kKing}) {
        ClusterOptions o = MaliciousOptions(n, relay);
        RunResult mal = testkit::RunOpWith(kField, o, Flatten(as), DeterminantPipeline(as, m));
        o.engine.security = Security::kSemiHonest;
        RunResult semi = testkit::RunOpWith(kField, o, Flatten(as), DeterminantPipeline(as, m));
        ExpectAllOk(mal);
        ExpectAllOk(semi);
        for (int party = 0; party < n; ++party) {
          EXPECT_TRUE(PipelineIsRight(as, is_perm, mal.opened[party])) << n << " " << m << " " << party;
        }
        const EngineStats& st = mal.parties[0].total_stats;
        EXPECT_GT(st.verifications, 0u);
        // Every product of the pipeline is covered: at least the determinant's R_q, M_q, e and
        // tree products of every matrix and point.
        EXPECT_GE(st.verified_products, as.size() * m * (2 * m * m + m));
        const EngineStats& base = semi.parties[0].total_stats;
        std::printf("n=%d m=%zu %s: malicious/semi-honest bytes %.2f rounds %.2f\n", n, m,
                    relay == Relay::kKing ? "king" : "all-to-all",
                    static_cast<double>(st.bytes_sent) / base.bytes_sent,
                    static_cast<double>(st.rounds) / base.rounds);
      }
    }
  }
}

// One party adds an error to one element it sends in one round of a product, reshare, opening
// or king phase (random party, round, element, receiver and error): every honest party either
// gets the right answers or aborts with the integrity error. PRIVAUCTION_CHEAT_TRIALS sets
// the count (default 400, 60 under the sanitizers or qemu).
TEST(MaliciousDeterminants, RandomisedCheatsAreCaught) {
  std::mt19937_64 gen(59);
  const size_t m = 3;
  std::vector<bool> is_perm;
  std::vector<Matrix> as = OneHotMatrices(m, gen, &is_perm);
  as.resize(3);
  is_perm.resize(3);
  const char* env = std::getenv("PRIVAUCTION_CHEAT_TRIALS");
  const char* scale = std::getenv("PRIVAUCTION_AUCTION_SCALE");
  int trials = 400;
#ifdef PRIVAUCTION_SANITIZE_BUILD
  trials = 60;
#endif
  if (scale != nullptr && std::atof(scale) < 1) trials = 60;
  if (env != nullptr) trials = std::min(std::atoi(env), 1000);
  const CheatPhase phases[] = {CheatPhase::kMul, CheatPhase::kReshare, CheatPhase::kOpen,
                               CheatPhase::kKing, CheatPhase::kBits};
  std::map<std::tuple<int, int, int>, uint64_t> rounds_of;  // (relay, party, phase)
  int detected = 0, harmless = 0, fired = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const Relay relay = gen() % 2 ? Relay::kKing : Relay::kAllToAll;
    const int n = 3, party = static_cast<int>(gen() % n);
    const CheatPhase phase = phases[gen() % std::size(phases)];
    ClusterOptions o = MaliciousOptions(n, relay);
    o.test_hooks.cheat_party = party;
    const auto key = std::make_tuple(static_cast<int>(relay), party, static_cast<int>(phase));
    if (rounds_of.count(key) == 0) {
      o.test_hooks.cheat.phase = phase;
      o.test_hooks.cheat.occurrence = ~uint64_t{0};
      RunResult never = testkit::RunOpWith(kField, o, Flatten(as), DeterminantPipeline(as, m));
      rounds_of[key] = never.parties[party].total_stats.test_cheat_rounds;
    }
    if (rounds_of[key] == 0) {
      --trial;  // no such round here (kings only on the king relay)
      continue;
    }
    TestCheat& c = o.test_hooks.cheat;
    c.phase = phase;
    c.occurrence = gen() % rounds_of[key];
    c.element = gen();
    c.delta = 1 + gen() % (~uint64_t{0} - 1);
    c.victim = gen() % 2 ? -1 : static_cast<int>(gen() % n);
    RunResult r = testkit::RunOpWith(kField, o, Flatten(as), DeterminantPipeline(as, m));
    ASSERT_EQ(r.parties.size(), static_cast<size_t>(n));
    if (r.parties[party].total_stats.test_cheats > 0) ++fired;
    bool caught = false;
    for (int i = 0; i < n; ++i) {
      if (i == party) continue;
      const Status& s = r.parties[i].status;
      if (s.ok()) {
        ASSERT_TRUE(PipelineIsRight(as, is_perm, r.opened[i]))
            << "undetected: party " << party << " cheated at " << CheatPhaseName(phase)
            << " round " << c.occurrence << "; party " << i << " opened a wrong answer";
      } else {
        ASSERT_TRUE(s.abort_info().has_value()) << s.ToString();
        ASSERT_EQ(s.abort_info()->cause, StatusCode::kIntegrity) << s.ToString();
        caught = true;
      }
    }
    if (caught) {
      ++detected;
    } else if (r.parties[party].total_stats.test_cheats > 0) {
      ++harmless;
    }
  }
  EXPECT_GT(detected, trials / 2);
  std::printf("determinant cheats: %d trials, %d fired, %d detected, %d fired without effect, "
              "0 wrong answers\n", trials, fired, detected, harmless);
}

TEST(PublicDeterminant, AgreesWithPlainDet) {
  std::mt19937_64 gen(41);
  for (size_t m = 0; m <= 9; ++m) {
    std::vector<bool> singular;
    for (const Matrix& a : TestMatrices(kField, std::max<size_t>(m, 1), gen, &singular)) {
      EXPECT_EQ(PublicDeterminant(kField, a), PlainDet(kField, a));
    }
  }
  EXPECT_EQ(PublicDeterminant(kField, {}), kField.One());
}

}  // namespace
}  // namespace privauction
