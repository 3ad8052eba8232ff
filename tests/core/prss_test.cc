#include "privauction/prss.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "privauction/field.h"
#include "privauction/random.h"
#include "privauction/shamir.h"

namespace privauction {
namespace {

using KeyMap = std::map<PartySet, Prg::Seed>;

// The trusted set-up in one place: for each coalition T of size t a fresh key, handed to every
// party outside T. Also returns the full key list for reference computations.
std::vector<KeyMap> DealKeys(int n, int t, Prg& rng, KeyMap* all = nullptr) {
  std::vector<KeyMap> keys(static_cast<size_t>(n));
  for (PartySet c : Prss::Coalitions(n, t)) {
    const Prg::Seed k = rng.NextKey();
    if (all != nullptr) (*all)[c] = k;
    for (int i = 0; i < n; ++i) {
      if ((c >> i & 1) == 0) keys[static_cast<size_t>(i)][c] = k;
    }
  }
  return keys;
}

std::vector<Prss> MakeAll(const Shamir& shamir, const std::vector<KeyMap>& keys, PrfKind kind) {
  std::vector<Prss> out;
  for (int i = 0; i < shamir.parties(); ++i) {
    auto p = Prss::Create(shamir, i, keys[static_cast<size_t>(i)], kind);
    EXPECT_TRUE(p.ok()) << p.status().ToString();
    out.push_back(std::move(p).value());
  }
  return out;
}

// shares[k][i]: party i's share of value k.
std::vector<std::vector<Fp>> Transpose(const std::vector<std::vector<Fp>>& by_party) {
  const size_t n = by_party.size(), count = by_party[0].size();
  std::vector<std::vector<Fp>> out(count, std::vector<Fp>(n));
  for (size_t i = 0; i < n; ++i) {
    for (size_t k = 0; k < count; ++k) out[k][i] = by_party[i][k];
  }
  return out;
}

std::vector<std::vector<Fp>> RandomSharesOfAll(const std::vector<Prss>& prss, uint64_t counter,
                                               size_t count) {
  std::vector<std::vector<Fp>> by_party;
  for (const Prss& p : prss) {
    std::vector<Fp> s(count);
    p.RandomShares(counter, count, s.data());
    by_party.push_back(std::move(s));
  }
  return Transpose(by_party);
}

std::vector<std::vector<Fp>> ZeroSharesOfAll(const std::vector<Prss>& prss, uint64_t counter,
                                             size_t count) {
  std::vector<std::vector<Fp>> by_party;
  for (const Prss& p : prss) {
    std::vector<Fp> s(count);
    p.ZeroShares(counter, count, s.data());
    by_party.push_back(std::move(s));
  }
  return Transpose(by_party);
}

// Whether shares (of all N parties) lie on a polynomial of degree <= `degree`, via the
// extrapolation matrix of a (max(N, 2 degree + 1), degree) Shamir scheme.
bool ConsistentWithDegree(const Field& f, int degree, const std::vector<Fp>& shares) {
  const int n = static_cast<int>(shares.size());
  if (degree + 1 >= n) return true;
  auto big = Shamir::Create(f, std::max(n, 2 * degree + 1), degree, /*allow_t0=*/true);
  EXPECT_TRUE(big.ok()) << big.status().ToString();
  const auto& e = big->ExtrapolationMatrix();
  for (int k = degree + 1; k < n; ++k) {
    const auto& row = e[static_cast<size_t>(k - degree - 1)];
    Fp pred = f.Zero();
    for (int j = 0; j <= degree; ++j) {
      pred = f.Add(pred, f.Mul(row[static_cast<size_t>(j)], shares[static_cast<size_t>(j)]));
    }
    if (pred != shares[static_cast<size_t>(k)]) return false;
  }
  return true;
}

std::vector<Fp> Select(PartySet set, const std::vector<Fp>& shares) {
  std::vector<Fp> out;
  for (int i : Members(set)) out.push_back(shares[static_cast<size_t>(i)]);
  return out;
}

TEST(PrssCoalitionsTest, AllSubsetsOfSizeTInIncreasingOrder) {
  for (int n = 1; n <= 12; ++n) {
    for (int t = 0; t <= n; ++t) {
      const auto c = Prss::Coalitions(n, t);
      EXPECT_EQ(c.size(), Prss::CoalitionCount(n, t)) << n << " " << t;
      EXPECT_TRUE(std::is_sorted(c.begin(), c.end()));
      EXPECT_EQ(std::set<PartySet>(c.begin(), c.end()).size(), c.size());
      for (PartySet m : c) {
        EXPECT_EQ(std::popcount(m), t);
        EXPECT_EQ(m & ~AllParties(n), 0u);
      }
      // Brute force.
      size_t brute = 0;
      for (PartySet m = 0; m <= AllParties(n); ++m) brute += std::popcount(m) == t ? 1 : 0;
      EXPECT_EQ(c.size(), brute);
    }
  }
  EXPECT_EQ(Prss::Coalitions(5, 2),
            (std::vector<PartySet>{0b00011, 0b00101, 0b00110, 0b01001, 0b01010, 0b01100, 0b10001,
                                   0b10010, 0b10100, 0b11000}));
  EXPECT_EQ(Prss::Coalitions(4, 0), std::vector<PartySet>{0});
  // 64-bit edge cases of the enumeration.
  EXPECT_EQ(Prss::Coalitions(64, 1).size(), 64u);
  EXPECT_EQ(Prss::Coalitions(64, 63).size(), 64u);
  EXPECT_EQ(Prss::Coalitions(64, 64), std::vector<PartySet>{~PartySet{0}});
  EXPECT_EQ(Prss::Coalitions(64, 2).size(), 2016u);
  EXPECT_EQ(Prss::Coalitions(64, 2).back(), (PartySet{3} << 62));
  EXPECT_TRUE(Prss::Coalitions(3, 4).empty());
  EXPECT_EQ(Prss::CoalitionCount(11, 5), 462u);
  EXPECT_EQ(Prss::CoalitionCount(10, 5), 252u);
  EXPECT_EQ(Prss::CoalitionCount(64, 32), 1832624140942590534ull);
  EXPECT_EQ(Prss::CoalitionCount(3, 4), 0u);
}

// Every PRSS property under both ciphers (random.h, PrfKind).
class PrssTest : public ::testing::TestWithParam<PrfKind> {};

INSTANTIATE_TEST_SUITE_P(BothCiphers, PrssTest,
                         ::testing::Values(PrfKind::kAes128, PrfKind::kChaCha20),
                         [](const auto& info) { return std::string(PrfKindName(info.param)); });

TEST_P(PrssTest, RandomSharesAreConsistentDegreeTSharings) {
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(1);
  for (int n = 3; n <= 9; ++n) {
    for (int t = 1; 2 * t < n; ++t) {
      auto shamir = Shamir::Create(f, n, t);
      ASSERT_TRUE(shamir.ok());
      KeyMap all_keys;
      const auto keys = DealKeys(n, t, rng, &all_keys);
      for (const KeyMap& k : keys) EXPECT_EQ(k.size(), Prss::CoalitionCount(n - 1, t));
      const auto prss = MakeAll(*shamir, keys, GetParam());

      constexpr size_t kCount = 8;
      const uint64_t counter = 1000;
      const auto shares = RandomSharesOfAll(prss, counter, kCount);
      std::set<u128> values;
      for (size_t k = 0; k < kCount; ++k) {
        const auto& s = shares[k];
        ASSERT_TRUE(ConsistentWithDegree(f, t, s)) << "n=" << n << " t=" << t;
        auto secret = shamir->Reconstruct(AllParties(n), s);
        ASSERT_TRUE(secret.ok());
        for (PartySet set = 1; set <= AllParties(n); ++set) {
          if (std::popcount(set) != t + 1) continue;
          auto got = shamir->Reconstruct(set, Select(set, s));
          ASSERT_TRUE(got.ok());
          ASSERT_EQ(*got, *secret) << "n=" << n << " t=" << t << " set=" << set;
        }
        // The shared value is sum over all coalitions of PRF(r_T, c), since f_T(0) = 1.
        Fp expect = f.Zero();
        for (const auto& [mask, key] : all_keys) {
          Fp v;
          Prf(key, GetParam()).ExpandElements(f, counter + k, 1, &v);
          expect = f.Add(expect, v);
        }
        EXPECT_EQ(*secret, expect);
        values.insert(secret->v);
      }
      // Different counters give different values.
      EXPECT_EQ(values.size(), kCount);
      const auto later = RandomSharesOfAll(prss, counter + kCount, 1);
      auto later_secret = shamir->Reconstruct(AllParties(n), later[0]);
      ASSERT_TRUE(later_secret.ok());
      EXPECT_EQ(values.count(later_secret->v), 0u);
      // Counter k of a batch equals a single call at counter + k.
      const auto single = RandomSharesOfAll(prss, counter + 3, 1);
      EXPECT_EQ(single[0], shares[3]);
    }
  }
}

// Party i's zero share is sum over T not containing i, l = 1..t of PRF(r_T, c t + l - 1) x^l
// f_T(x), x = i + 1 (prss.h), computed here term by term with full field products. Covers both
// arithmetic paths: the sum in words reduced once (GF(2^127 - 1)) and Horner's rule (any other
// prime field; GF(2^127 - 1) too from N = 29 on, where x^t no longer fits a word).
TEST_P(PrssTest, ZeroSharesFollowTheirFormulaOnEveryArithmeticPath) {
  auto generic = Field::FromModulus((static_cast<u128>(1) << 126) + 7);
  ASSERT_TRUE(generic.ok());
  struct Case {
    Field f;
    int n, t;
  };
  const Case cases[] = {{Field::Mersenne127(), 10, 4}, {Field::Mersenne127(), 31, 1},
                        {Field::Mersenne127(), 27, 2}, {*generic, 7, 3}};
  Prg rng = Prg::FromSeed(31);
  for (const Case& c : cases) {
    const Field& f = c.f;
    auto shamir = Shamir::Create(f, c.n, c.t);
    ASSERT_TRUE(shamir.ok());
    KeyMap all;
    const auto keys = DealKeys(c.n, c.t, rng, &all);
    for (int i : {0, c.n / 2, c.n - 1}) {
      auto p = Prss::Create(*shamir, i, keys[static_cast<size_t>(i)], GetParam());
      ASSERT_TRUE(p.ok());
      constexpr size_t kCount = 5;
      const uint64_t counter = 1000;
      std::vector<Fp> got(kCount);
      p->ZeroShares(counter, kCount, got.data());
      const Fp x = shamir->Point(i);
      for (size_t k = 0; k < kCount; ++k) {
        Fp expect = f.Zero();
        for (const auto& [mask, key] : all) {
          if ((mask >> i & 1) != 0) continue;
          Fp fx = f.One();  // f_T(x) = prod_{j in T} (x_j - x) / x_j
          for (int j = 0; j < c.n; ++j) {
            if ((mask >> j & 1) == 0) continue;
            const Fp xj = shamir->Point(j);
            fx = f.Mul(fx, f.Mul(f.Sub(xj, x), f.Inv(xj)));
          }
          std::vector<Fp> coef(static_cast<size_t>(c.t));
          Prf(key, GetParam()).ExpandElements(f, counter + k * static_cast<uint64_t>(c.t),
                                  static_cast<size_t>(c.t), coef.data());
          Fp xl = f.One();
          for (int l = 1; l <= c.t; ++l) {
            xl = f.Mul(xl, x);
            expect = f.Add(expect, f.Mul(coef[static_cast<size_t>(l - 1)], f.Mul(xl, fx)));
          }
        }
        EXPECT_EQ(got[k], expect) << "n=" << c.n << " t=" << c.t << " party " << i;
      }
    }
  }
}

// prf_bytes: C(N - 1, t) keys, 16 bytes per output in GF(2^127 - 1) (32 elsewhere); a zero
// sharing takes t outputs per key.
TEST_P(PrssTest, CountsThePrfBytesItDraws) {
  Prg rng = Prg::FromSeed(9);
  auto generic = Field::FromModulus((static_cast<u128>(1) << 126) + 7);
  ASSERT_TRUE(generic.ok());
  for (const Field& f : {Field::Mersenne127(), *generic}) {
    const uint64_t width = f.is_mersenne127() ? 16 : 32;
    for (auto [n, t] : {std::pair{3, 1}, std::pair{5, 2}, std::pair{7, 3}}) {
      auto shamir = Shamir::Create(f, n, t);
      ASSERT_TRUE(shamir.ok());
      const auto keys = DealKeys(n, t, rng);
      auto p = Prss::Create(*shamir, 0, keys[0], GetParam());
      ASSERT_TRUE(p.ok());
      const uint64_t k = Prss::CoalitionCount(n - 1, t);
      EXPECT_EQ(p->prf_bytes(), 0u);
      std::vector<Fp> out(300);
      p->RandomShares(0, 300, out.data());
      EXPECT_EQ(p->prf_bytes(), 300 * k * width) << n;
      p->ZeroShares(300, 100, out.data());
      EXPECT_EQ(p->prf_bytes(), (300 + 100 * static_cast<uint64_t>(t)) * k * width) << n;
      p->RandomIntegerShares(10000, 50, 40, out.data());  // 16 bytes per integer in any field
      EXPECT_EQ(p->prf_bytes(),
                (300 + 100 * static_cast<uint64_t>(t)) * k * width + 50 * k * 16) << n;
    }
  }
}

TEST_P(PrssTest, LargeBatchesMatchSmallOnes) {
  // Crosses the internal chunking of RandomShares and ZeroShares.
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(2);
  auto shamir = Shamir::Create(f, 7, 3);
  ASSERT_TRUE(shamir.ok());
  const auto keys = DealKeys(7, 3, rng);
  auto p = Prss::Create(*shamir, 2, keys[2], GetParam());
  ASSERT_TRUE(p.ok());
  constexpr size_t kCount = 700;
  std::vector<Fp> big(kCount), zbig(kCount);
  p->RandomShares(50, kCount, big.data());
  p->ZeroShares(50, kCount, zbig.data());
  for (size_t k = 0; k < kCount; k += 37) {
    Fp one, zone;
    p->RandomShares(50 + k, 1, &one);
    EXPECT_EQ(one, big[k]);
    p->ZeroShares(50 + k * p->ZeroCounters(1), 1, &zone);
    EXPECT_EQ(zone, zbig[k]);
  }
}

TEST_P(PrssTest, ZeroSharesAreDegree2tSharingsOfZero) {
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(3);
  for (int n = 3; n <= 9; ++n) {
    for (int t = 1; 2 * t < n; ++t) {
      auto shamir = Shamir::Create(f, n, t);
      ASSERT_TRUE(shamir.ok());
      const auto prss = MakeAll(*shamir, DealKeys(n, t, rng), GetParam());
      EXPECT_EQ(prss[0].ZeroCounters(5), 5u * static_cast<uint64_t>(t));
      EXPECT_EQ(Prss::RandomCounters(5), 5u);

      constexpr size_t kCount = 8;
      const uint64_t counter = 77;
      const auto shares = ZeroSharesOfAll(prss, counter, kCount);
      const auto& r = shamir->RecombinationVector();
      auto first_2t1 = shamir->LagrangeAtZero(AllParties(2 * t + 1));
      int not_degree_t = 0;
      std::set<u128> first_shares;
      for (size_t k = 0; k < kCount; ++k) {
        const auto& s = shares[k];
        Fp acc = f.Zero();
        for (int j = 0; j < n; ++j) {
          acc = f.Add(acc, f.Mul(r[static_cast<size_t>(j)], s[static_cast<size_t>(j)]));
        }
        EXPECT_EQ(acc, f.Zero()) << "n=" << n << " t=" << t;
        Fp acc2 = f.Zero();
        for (int j = 0; j <= 2 * t; ++j) {
          acc2 = f.Add(acc2, f.Mul((*first_2t1)[static_cast<size_t>(j)], s[static_cast<size_t>(j)]));
        }
        EXPECT_EQ(acc2, f.Zero());
        EXPECT_TRUE(ConsistentWithDegree(f, 2 * t, s)) << "n=" << n << " t=" << t;
        not_degree_t += ConsistentWithDegree(f, t, s) ? 0 : 1;
        first_shares.insert(s[0].v);
      }
      // A degree-2t sharing of zero is (with overwhelming probability) not of degree t.
      EXPECT_EQ(not_degree_t, static_cast<int>(kCount)) << "n=" << n << " t=" << t;
      // The shares themselves are random, not identically zero.
      EXPECT_EQ(first_shares.size(), kCount);
      EXPECT_EQ(first_shares.count(0), 0u);
      // Zero sharing k uses counters counter + k t .. counter + k t + t - 1.
      const auto next = ZeroSharesOfAll(prss, counter + prss[0].ZeroCounters(2), 1);
      EXPECT_EQ(next[0], shares[2]);
    }
  }
}

TEST_P(PrssTest, SharesOfZeroPlusRandomStillReconstructTheRandomValue) {
  // The use in multiplication: masking a degree-2t value with a zero sharing does not change it.
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(4);
  auto shamir = Shamir::Create(f, 7, 3);
  ASSERT_TRUE(shamir.ok());
  const auto prss = MakeAll(*shamir, DealKeys(7, 3, rng), GetParam());
  const auto a = RandomSharesOfAll(prss, 0, 1)[0];
  const auto b = RandomSharesOfAll(prss, 1, 1)[0];
  const auto z = ZeroSharesOfAll(prss, 0, 1)[0];
  auto va = shamir->Reconstruct(AllParties(7), a);
  auto vb = shamir->Reconstruct(AllParties(7), b);
  ASSERT_TRUE(va.ok() && vb.ok());
  Fp acc = f.Zero();
  for (size_t j = 0; j < 7; ++j) {
    acc = f.Add(acc, f.Mul(shamir->RecombinationVector()[j], f.Add(f.Mul(a[j], b[j]), z[j])));
  }
  EXPECT_EQ(acc, f.Mul(*va, *vb));
}

TEST_P(PrssTest, CreateRejectsMissingOrExtraKeys) {
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(5);
  auto shamir = Shamir::Create(f, 5, 2);
  ASSERT_TRUE(shamir.ok());
  const auto keys = DealKeys(5, 2, rng);
  const int self = 1;
  ASSERT_TRUE(Prss::Create(*shamir, self, keys[self], GetParam()).ok());

  // Missing: drop each key in turn.
  for (const auto& [mask, key] : keys[self]) {
    KeyMap k = keys[self];
    k.erase(mask);
    auto p = Prss::Create(*shamir, self, k);
    ASSERT_FALSE(p.ok());
    EXPECT_EQ(p.status().code(), StatusCode::kInvalidArgument);
  }
  // Empty map.
  EXPECT_FALSE(Prss::Create(*shamir, self, {}).ok());
  // Extra: a coalition containing self, a set of the wrong size, a set outside the parties.
  for (PartySet extra : {PartySet{0b00011}, PartySet{0b00100}, PartySet{0b11100}, PartySet{0b1000001}}) {
    KeyMap k = keys[self];
    k[extra] = rng.NextKey();
    auto p = Prss::Create(*shamir, self, k);
    ASSERT_FALSE(p.ok()) << extra;
    EXPECT_EQ(p.status().code(), StatusCode::kInvalidArgument);
  }
  // Another party's key set (it has the keys of coalitions containing `self`).
  EXPECT_FALSE(Prss::Create(*shamir, self, keys[0]).ok());
  // Party index out of range.
  EXPECT_FALSE(Prss::Create(*shamir, -1, keys[self]).ok());
  EXPECT_FALSE(Prss::Create(*shamir, 5, keys[self]).ok());
}

TEST_P(PrssTest, ThresholdZero) {
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(6);
  auto shamir = Shamir::Create(f, 3, 0, /*allow_t0=*/true);
  ASSERT_TRUE(shamir.ok());
  EXPECT_EQ(Prss::Coalitions(3, 0), std::vector<PartySet>{0});
  KeyMap all;
  const auto keys = DealKeys(3, 0, rng, &all);
  ASSERT_EQ(all.size(), 1u);
  for (const KeyMap& k : keys) {
    ASSERT_EQ(k.size(), 1u);
    EXPECT_EQ(k.begin()->first, 0u);
  }
  const auto prss = MakeAll(*shamir, keys, GetParam());
  const auto shares = RandomSharesOfAll(prss, 10, 4);
  for (size_t k = 0; k < 4; ++k) {
    // Degree 0: every party holds the value itself, PRF(r_empty, c).
    Fp expect;
    Prf(all.begin()->second, GetParam()).ExpandElements(f, 10 + k, 1, &expect);
    for (Fp s : shares[k]) EXPECT_EQ(s, expect);
  }
  EXPECT_NE(shares[0][0], shares[1][0]);
  EXPECT_EQ(prss[0].ZeroCounters(4), 0u);
  for (const auto& z : ZeroSharesOfAll(prss, 10, 4)) {
    for (Fp s : z) EXPECT_EQ(s, f.Zero());
  }
}

TEST_P(PrssTest, SmallField) {
  // Everything also works in a small field (consistency is exact, not probabilistic there).
  auto field = Field::FromModulus(13);
  ASSERT_TRUE(field.ok());
  const Field& f = *field;
  Prg rng = Prg::FromSeed(7);
  auto shamir = Shamir::Create(f, 5, 2);
  ASSERT_TRUE(shamir.ok());
  const auto prss = MakeAll(*shamir, DealKeys(5, 2, rng), GetParam());
  for (const auto& s : RandomSharesOfAll(prss, 0, 50)) {
    for (Fp x : s) EXPECT_LT(x.v, 13u);
    EXPECT_TRUE(ConsistentWithDegree(f, 2, s));
  }
  for (const auto& s : ZeroSharesOfAll(prss, 0, 50)) {
    Fp acc = f.Zero();
    for (size_t j = 0; j < 5; ++j) acc = f.Add(acc, f.Mul(shamir->RecombinationVector()[j], s[j]));
    EXPECT_EQ(acc, f.Zero());
  }
}

}  // namespace
}  // namespace privauction
