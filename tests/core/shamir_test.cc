#include "privauction/shamir.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstdio>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "privauction/field.h"
#include "privauction/random.h"
#include "privauction/testkit/chi_square.h"

namespace privauction {
namespace {

using testkit::ChiSquareUniform;
using testkit::ChiSquareTwoSample;

Shamir MakeShamir(const Field& f, int n, int t, bool allow_t0 = false) {
  auto s = Shamir::Create(f, n, t, allow_t0);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return std::move(s).value();
}

std::vector<Fp> Select(PartySet set, const std::vector<Fp>& shares) {
  std::vector<Fp> out;
  for (int i : Members(set)) out.push_back(shares[static_cast<size_t>(i)]);
  return out;
}

TEST(MembersTest, ListsBitsInIncreasingOrder) {
  EXPECT_EQ(Members(0), std::vector<int>{});
  EXPECT_EQ(Members(0b1011), (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(Members(PartySet{1} << 63), std::vector<int>{63});
  EXPECT_EQ(Members(AllParties(64)).size(), 64u);
  EXPECT_EQ(AllParties(5), 0b11111u);
}

// ShareEach splits by receiver: column k over the parties is a degree-t sharing of secrets[k],
// drawn in the order Share would draw it.
TEST(ShamirTest, ShareEachSplitsBySharingReceiver) {
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, 5, 2);
  const std::vector<Fp> secrets = {f.FromInt(7), f.Zero(), f.FromInt(-3), f.One()};
  Prg a = Prg::FromSeed(9), b = Prg::FromSeed(9);
  const std::vector<std::vector<Fp>> out = shamir.ShareEach(secrets, a);
  ASSERT_EQ(out.size(), 5u);
  for (const auto& row : out) ASSERT_EQ(row.size(), secrets.size());
  for (size_t k = 0; k < secrets.size(); ++k) {
    const std::vector<Fp> one = shamir.Share(secrets[k], b);
    std::vector<Fp> column;
    for (int j = 0; j < 5; ++j) column.push_back(out[j][k]);
    EXPECT_EQ(column, one) << "secret " << k;
    auto got = shamir.Reconstruct(0b10101, Select(0b10101, column));
    ASSERT_TRUE(got.ok()) << got.status().ToString();
    EXPECT_EQ(*got, secrets[k]);
  }
  EXPECT_EQ(shamir.ShareEach({}, a), std::vector<std::vector<Fp>>(5));
}

TEST(ShamirTest, ReconstructsFromEverySubsetOfAtLeastTPlusOne) {
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(1);
  for (int n = 3; n <= 11; ++n) {
    for (int t = 1; 2 * t < n; ++t) {
      const Shamir shamir = MakeShamir(f, n, t);
      std::vector<Fp> secrets = {f.Zero(), f.One(), f.FromInt(-1), rng.RandomElement(f),
                                 rng.RandomElement(f)};
      for (Fp secret : secrets) {
        const std::vector<Fp> shares = shamir.Share(secret, rng);
        ASSERT_EQ(shares.size(), static_cast<size_t>(n));
        int tested = 0;
        for (PartySet set = 1; set <= AllParties(n); ++set) {
          if (std::popcount(set) < t + 1) continue;
          auto got = shamir.Reconstruct(set, Select(set, shares));
          ASSERT_TRUE(got.ok()) << got.status().ToString();
          ASSERT_EQ(*got, secret) << "n=" << n << " t=" << t << " set=" << set;
          ++tested;
        }
        EXPECT_GT(tested, 0);
      }
    }
  }
}

TEST(ShamirTest, TSharesDoNotDetermineTheSecret) {
  // Interpolating t shares plus a wrong guess at a (t+1)-th point gives a different secret:
  // i.e. Reconstruct really uses t + 1 shares, and every share matters.
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(2);
  const Shamir shamir = MakeShamir(f, 7, 3);
  const Fp secret = rng.RandomElement(f);
  std::vector<Fp> shares = shamir.Share(secret, rng);
  for (int i = 0; i <= 3; ++i) {
    std::vector<Fp> bad = shares;
    bad[static_cast<size_t>(i)] = f.Add(bad[static_cast<size_t>(i)], f.One());
    auto got = shamir.Reconstruct(0b1111, Select(0b1111, bad));
    ASSERT_TRUE(got.ok());
    EXPECT_NE(*got, secret);
  }
}

TEST(ShamirTest, CreateErrors) {
  const Field f = Field::Mersenne127();
  const auto expect_invalid = [&](int n, int t, bool allow_t0) {
    auto s = Shamir::Create(f, n, t, allow_t0);
    EXPECT_FALSE(s.ok()) << n << " " << t;
    EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument) << n << " " << t;
    return s.status().message();
  };
  // N < 2t + 1.
  EXPECT_NE(expect_invalid(2, 1, false).find("2t + 1"), std::string::npos);
  expect_invalid(4, 2, false);
  expect_invalid(5, 3, false);
  expect_invalid(10, 5, false);
  // t = 0 only when explicitly allowed, with a message that explains why and what to do.
  for (int n : {1, 2, 3, 5}) {
    const std::string m = expect_invalid(n, 0, false);
    EXPECT_NE(m.find("t = 0 gives no privacy"), std::string::npos) << m;
    EXPECT_NE(m.find("N >= 3"), std::string::npos) << m;
    EXPECT_NE(m.find("helper peer"), std::string::npos) << m;
    EXPECT_TRUE(Shamir::Create(f, n, 0, /*allow_t0=*/true).ok()) << n;
  }
  // Party count out of [1, 64].
  expect_invalid(65, 1, false);
  expect_invalid(0, 0, true);
  expect_invalid(-3, 1, false);
  EXPECT_TRUE(Shamir::Create(f, 64, 31).ok());
  // Negative threshold.
  expect_invalid(5, -1, true);
  // Too few nonzero points in the field: GF(5) has 4.
  auto f5 = Field::FromModulus(5);
  ASSERT_TRUE(f5.ok());
  EXPECT_FALSE(Shamir::Create(*f5, 5, 2).ok());
  EXPECT_EQ(Shamir::Create(*f5, 5, 2).status().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(Shamir::Create(*f5, 4, 1).ok());
  // Valid boundary cases.
  EXPECT_TRUE(Shamir::Create(f, 3, 1).ok());
  EXPECT_TRUE(Shamir::Create(f, 11, 5).ok());
}

TEST(ShamirTest, ReconstructErrors) {
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(3);
  const Shamir shamir = MakeShamir(f, 5, 2);
  const auto shares = shamir.Share(f.FromInt(99), rng);
  // Too few members.
  EXPECT_EQ(shamir.Reconstruct(0b00011, Select(0b00011, shares)).status().code(),
            StatusCode::kInvalidArgument);
  // shares.size() != popcount(set).
  EXPECT_EQ(shamir.Reconstruct(0b00111, shares).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(shamir.Reconstruct(0b11111, Select(0b00111, shares)).status().code(),
            StatusCode::kInvalidArgument);
  // Parties beyond N.
  std::vector<Fp> four = Select(0b00111, shares);
  four.push_back(f.Zero());
  EXPECT_EQ(shamir.Reconstruct(0b100111, four).status().code(), StatusCode::kInvalidArgument);
  // Only the first t + 1 members are used: garbage in later shares is ignored.
  std::vector<Fp> all = shares;
  all[3] = f.FromInt(12345);
  all[4] = f.FromInt(777);
  auto got = shamir.Reconstruct(AllParties(5), all);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(*got, f.FromInt(99));
}

TEST(ShamirTest, ShareIsDeterministicForAFixedSeed) {
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, 7, 3);
  Prg a = Prg::FromSeed(99, 4);
  Prg b = Prg::FromSeed(99, 4);
  Prg c = Prg::FromSeed(100, 4);
  const Fp secret = f.FromInt(31337);
  for (int i = 0; i < 10; ++i) {
    const auto sa = shamir.Share(secret, a);
    EXPECT_EQ(sa, shamir.Share(secret, b));
    EXPECT_NE(sa, shamir.Share(secret, c));
  }
  // The pointer overload writes the same values as the vector one.
  Prg d = Prg::FromSeed(5);
  Prg e = Prg::FromSeed(5);
  std::vector<Fp> out(7);
  shamir.Share(secret, d, out.data());
  EXPECT_EQ(out, shamir.Share(secret, e));
}

TEST(ShamirTest, ShareUsesTRandomCoefficients) {
  // Share draws exactly t elements: the next draw from the same Prg matches a Prg that skipped
  // t elements.
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, 9, 4);
  Prg a = Prg::FromSeed(8);
  Prg b = Prg::FromSeed(8);
  (void)shamir.Share(f.One(), a);
  for (int i = 0; i < 4; ++i) (void)b.RandomElement(f);
  EXPECT_EQ(a.RandomElement(f), b.RandomElement(f));
}

TEST(ShamirTest, ThresholdZeroSharesAreTheSecret) {
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, 3, 0, /*allow_t0=*/true);
  Prg rng = Prg::FromSeed(4);
  const Fp secret = f.FromInt(4242);
  const auto shares = shamir.Share(secret, rng);
  for (Fp s : shares) EXPECT_EQ(s, secret);
  for (int i = 0; i < 3; ++i) {
    auto got = shamir.Reconstruct(PartySet{1} << i, {shares[static_cast<size_t>(i)]});
    ASSERT_TRUE(got.ok());
    EXPECT_EQ(*got, secret);
  }
}

TEST(ShamirTest, RecombinationVectorRecoversDegree2tSharings) {
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(5);
  for (int n = 3; n <= 11; ++n) {
    for (int t = 1; 2 * t < n; ++t) {
      const Shamir shamir = MakeShamir(f, n, t);
      const auto& r = shamir.RecombinationVector();
      ASSERT_EQ(r.size(), static_cast<size_t>(n));
      for (int degree : {t, 2 * t, n - 1}) {
        for (int rep = 0; rep < 3; ++rep) {
          const Fp secret = rng.RandomElement(f);
          std::vector<Fp> shares(static_cast<size_t>(n));
          shamir.ShareWithDegree(secret, degree, rng, shares.data());
          Fp acc = f.Zero();
          for (int j = 0; j < n; ++j) {
            acc = f.Add(acc, f.Mul(r[static_cast<size_t>(j)], shares[static_cast<size_t>(j)]));
          }
          EXPECT_EQ(acc, secret) << "n=" << n << " t=" << t << " degree=" << degree;
        }
      }
      // The product of two degree-t sharings is a degree-2t sharing of the product.
      const Fp a = rng.RandomElement(f), b = rng.RandomElement(f);
      const auto sa = shamir.Share(a, rng), sb = shamir.Share(b, rng);
      Fp acc = f.Zero();
      for (int j = 0; j < n; ++j) {
        const size_t k = static_cast<size_t>(j);
        acc = f.Add(acc, f.Mul(r[k], f.Mul(sa[k], sb[k])));
      }
      EXPECT_EQ(acc, f.Mul(a, b)) << "n=" << n << " t=" << t;
    }
  }
}

TEST(ShamirTest, RecombinationFailsForDegreeN) {
  // Degree N is one too many for N points: the recombination vector no longer gives f(0).
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(6);
  const Shamir shamir = MakeShamir(f, 5, 2);
  const Fp secret = f.FromInt(5);
  std::vector<Fp> shares(5);
  shamir.ShareWithDegree(secret, 5, rng, shares.data());
  Fp acc = f.Zero();
  for (size_t j = 0; j < 5; ++j) acc = f.Add(acc, f.Mul(shamir.RecombinationVector()[j], shares[j]));
  EXPECT_NE(acc, secret);
}

TEST(ShamirTest, ExtrapolationMatrixPredictsTheRemainingShares) {
  const Field f = Field::Mersenne127();
  Prg rng = Prg::FromSeed(7);
  for (int n = 3; n <= 11; ++n) {
    for (int t = 1; 2 * t < n; ++t) {
      const Shamir shamir = MakeShamir(f, n, t);
      const auto& e = shamir.ExtrapolationMatrix();
      ASSERT_EQ(e.size(), static_cast<size_t>(n - t - 1));
      for (int rep = 0; rep < 3; ++rep) {
        const auto shares = shamir.Share(rng.RandomElement(f), rng);
        std::vector<Fp> wrong(static_cast<size_t>(n));
        shamir.ShareWithDegree(rng.RandomElement(f), t + 1, rng, wrong.data());
        for (int k = t + 1; k < n; ++k) {
          const auto& row = e[static_cast<size_t>(k - t - 1)];
          ASSERT_EQ(row.size(), static_cast<size_t>(t + 1));
          Fp pred = f.Zero(), pred_wrong = f.Zero();
          for (int j = 0; j <= t; ++j) {
            const size_t jj = static_cast<size_t>(j);
            pred = f.Add(pred, f.Mul(row[jj], shares[jj]));
            pred_wrong = f.Add(pred_wrong, f.Mul(row[jj], wrong[jj]));
          }
          EXPECT_EQ(pred, shares[static_cast<size_t>(k)]) << "n=" << n << " t=" << t << " k=" << k;
          // A degree t + 1 polynomial is (with overwhelming probability) not predicted.
          EXPECT_NE(pred_wrong, wrong[static_cast<size_t>(k)]);
        }
      }
    }
  }
}

TEST(ShamirTest, LagrangeCacheReturnsTheSameWeights) {
  const Field f = Field::Mersenne127();
  const Shamir shamir = MakeShamir(f, 7, 3);
  const auto w1 = shamir.LagrangeAtZero(0b1010101);
  const auto w2 = shamir.LagrangeAtZero(0b1010101);
  EXPECT_EQ(w1.get(), w2.get());
  ASSERT_EQ(w1->size(), 4u);
  // Weights at zero sum to 1 (they interpolate the constant polynomial 1).
  Fp sum = f.Zero();
  for (Fp w : *w1) sum = f.Add(sum, w);
  EXPECT_EQ(sum, f.One());
  // Copies share the cache; concurrent use is safe.
  const Shamir copy = shamir;
  EXPECT_EQ(copy.LagrangeAtZero(0b1010101).get(), w1.get());
  std::vector<std::thread> threads;
  for (int th = 0; th < 4; ++th) {
    threads.emplace_back([&shamir] {
      for (PartySet set = 1; set < 128; ++set) {
        if (std::popcount(set) == 4) (void)shamir.LagrangeAtZero(set);
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(shamir.LagrangeAtZero(0b1010101).get(), w1.get());
}

// ----- Statistical privacy test --------------------------------------------------------------
//
// Over GF(11) with N = 5, t = 2, the pair of shares of any two parties must be uniform on
// GF(11)^2 (121 cells) and independent of the secret. We draw 60,000 sharings of secret 0 and
// 60,000 of secret 7 from a fixed-seed Prg and apply
//   * a chi-square goodness-of-fit test against uniform (df = 120), and
//   * a chi-square two-sample homogeneity test between the two secrets (df = 120),
// for the pairs {0, 2} and {1, 4}. The critical value is the upper 1e-6 quantile of chi^2(120),
// 208.50 (computed from the regularised incomplete gamma function); a correct implementation
// exceeds it with probability 1e-6, and the seed is fixed, so the test is deterministic. We also
// require the statistic to be above the lower 1e-6 quantile, 60.15, which catches "too perfect"
// (non-random, e.g. cyclic) share sequences.
//
// (For a fixed secret, the shares of any t parties are an affine bijection of the t random
// coefficients, so the goodness-of-fit statistic is the same for both pairs of one secret: it is
// really a test of the coefficient stream. Independence of the secret is what the two-sample
// test checks.)
//
// Negative controls show that the statistic can fail: shares from a polynomial of degree t - 1
// (where 2 shares determine the secret) are far from uniform, and t + 1 = 3 genuine shares are
// far from independent of the secret (disjoint supports: the statistic equals the sample size,
// against the 1e-6 critical value 1589.7 of chi^2(1330)).
constexpr double kChi2Df120Upper = 208.50;
constexpr double kChi2Df120Lower = 60.15;
constexpr double kChi2Df1330Upper = 1589.7;

struct Histograms {
  std::vector<uint64_t> pair02, pair14, triple012;
};

Histograms Sample(const Shamir& shamir, Fp secret, int degree, int samples, Prg& rng) {
  const uint64_t p = static_cast<uint64_t>(shamir.field().modulus());
  Histograms h{std::vector<uint64_t>(p * p), std::vector<uint64_t>(p * p),
               std::vector<uint64_t>(p * p * p)};
  std::vector<Fp> s(static_cast<size_t>(shamir.parties()));
  for (int i = 0; i < samples; ++i) {
    shamir.ShareWithDegree(secret, degree, rng, s.data());
    const auto v = [&](int j) { return static_cast<uint64_t>(s[static_cast<size_t>(j)].v); };
    ++h.pair02[v(0) * p + v(2)];
    ++h.pair14[v(1) * p + v(4)];
    ++h.triple012[(v(0) * p + v(1)) * p + v(2)];
  }
  return h;
}

TEST(ShamirStatisticalTest, AnyTSharesAreUniformAndIndependentOfTheSecret) {
  auto field = Field::FromModulus(11);
  ASSERT_TRUE(field.ok());
  const Field& f = *field;
  const Shamir shamir = MakeShamir(f, 5, 2);
  constexpr int kSamples = 60000;
  Prg rng = Prg::FromSeed(20240611, 1);
  const Histograms h0 = Sample(shamir, f.FromInt(0), 2, kSamples, rng);
  const Histograms h7 = Sample(shamir, f.FromInt(7), 2, kSamples, rng);

  for (const auto& [name, h] : {std::pair{"secret 0", &h0}, std::pair{"secret 7", &h7}}) {
    for (const auto& [pair, counts] :
         {std::pair{"{0,2}", &h->pair02}, std::pair{"{1,4}", &h->pair14}}) {
      const double chi2 = ChiSquareUniform(*counts, kSamples);
      std::printf("  chi2 vs uniform, %s, parties %s: %.1f (df 120, bounds %.2f..%.2f)\n", name,
                  pair, chi2, kChi2Df120Lower, kChi2Df120Upper);
      EXPECT_LT(chi2, kChi2Df120Upper) << name << " " << pair;
      EXPECT_GT(chi2, kChi2Df120Lower) << name << " " << pair;
    }
  }
  for (const auto& [pair, a, b] : {std::tuple{"{0,2}", &h0.pair02, &h7.pair02},
                                   std::tuple{"{1,4}", &h0.pair14, &h7.pair14}}) {
    const double chi2 = ChiSquareTwoSample(*a, *b);
    std::printf("  chi2 two-sample secret 0 vs 7, parties %s: %.1f (df 120)\n", pair, chi2);
    EXPECT_LT(chi2, kChi2Df120Upper) << pair;
    EXPECT_GT(chi2, kChi2Df120Lower) << pair;
  }

  // Negative control 1: t + 1 = 3 shares determine the secret, so the two secrets' triples
  // have disjoint supports and the homogeneity statistic is the full sample size.
  const double triple = ChiSquareTwoSample(h0.triple012, h7.triple012);
  std::printf("  negative control: chi2 two-sample, 3 shares {0,1,2}: %.1f (df 1330, crit %.1f)\n",
              triple, kChi2Df1330Upper);
  EXPECT_GT(triple, kChi2Df1330Upper);
  EXPECT_DOUBLE_EQ(triple, 2.0 * kSamples);
  // ... and every triple reconstructs its secret.
  for (size_t cell = 0; cell < h0.triple012.size(); ++cell) {
    if (h0.triple012[cell] == 0) continue;
    const std::vector<Fp> three = {Fp{cell / 121}, Fp{(cell / 11) % 11}, Fp{cell % 11}};
    auto got = shamir.Reconstruct(0b00111, three);
    ASSERT_TRUE(got.ok());
    EXPECT_EQ(*got, f.Zero());
  }

  // Negative control 2: a "sharing" of degree t - 1 = 1 leaks through 2 shares; the same
  // chi-square statistics on the same cells reject it by orders of magnitude.
  const Histograms b0 = Sample(shamir, f.FromInt(0), 1, kSamples, rng);
  const Histograms b7 = Sample(shamir, f.FromInt(7), 1, kSamples, rng);
  std::printf("  negative control: degree t-1 sharing, chi2 vs uniform, parties {0,2}: %.1f\n",
              ChiSquareUniform(b0.pair02, kSamples));
  EXPECT_GT(ChiSquareUniform(b0.pair02, kSamples), 100 * kChi2Df120Upper);
  EXPECT_GT(ChiSquareUniform(b7.pair14, kSamples), 100 * kChi2Df120Upper);
  EXPECT_GT(ChiSquareTwoSample(b0.pair02, b7.pair02), 100 * kChi2Df120Upper);
}

}  // namespace
}  // namespace privauction
