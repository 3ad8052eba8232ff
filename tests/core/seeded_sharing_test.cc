// Seeded dealing (seeded_sharing.h) against polynomials evaluated term by term: for a polynomial
// g of the map's degree, the anchor and the seeded peers' values of g must give every other
// point of g exactly.
#include "privauction/seeded_sharing.h"

#include <gtest/gtest.h>

#include <tuple>
#include <vector>

#include "privauction/field.h"
#include "privauction/random.h"
#include "privauction/shamir.h"

namespace privauction {
namespace {

Fp Evaluate(const Field& f, const std::vector<Fp>& coefficients, Fp x) {
  Fp v = f.Zero(), power = f.One();
  for (const Fp& c : coefficients) {
    v = f.Add(v, f.Mul(c, power));
    power = f.Mul(power, x);
  }
  return v;
}

void CheckEveryDealerAndDegree(const Field& f, int n, int t) {
  auto shamir = Shamir::Create(f, n, t);
  ASSERT_TRUE(shamir.ok()) << shamir.status().ToString();
  Prg rng = Prg::FromSeed(static_cast<uint64_t>(n * 100 + t));
  for (int dealer = 0; dealer < n; ++dealer) {
    for (int degree : {t, 2 * t}) {
      for (bool anchor_is_secret : {false, true}) {
        SCOPED_TRACE(testing::Message() << "N=" << n << " t=" << t << " dealer=" << dealer
                                        << " degree=" << degree << " secret=" << anchor_is_secret);
        const SeededSharingMap map = MakeSeededSharingMap(*shamir, dealer, degree, anchor_is_secret);
        ASSERT_EQ(map.weights.size(), static_cast<size_t>(n - degree));
        std::vector<Fp> g(degree + 1);
        for (Fp& c : g) c = rng.RandomElement(f);
        const Fp own = Evaluate(f, g, shamir->Point(dealer));
        const Fp secret = Evaluate(f, g, f.Zero());
        std::vector<Fp> seeded;
        for (int k = 1; k <= degree; ++k) {
          seeded.push_back(Evaluate(f, g, shamir->Point(SeededPeer(dealer, k, n))));
        }
        std::vector<Fp> derived(n - degree);
        ApplySeededSharing(f, map, anchor_is_secret ? secret : own, seeded.data(), derived.data());
        EXPECT_EQ(derived[0], anchor_is_secret ? own : secret);
        for (int k = degree + 1; k < n; ++k) {
          const int peer = SeededPeer(dealer, k, n);
          EXPECT_EQ(SeededPosition(dealer, peer, n), k);
          EXPECT_EQ(derived[k - degree], Evaluate(f, g, shamir->Point(peer))) << "peer " << peer;
        }
      }
    }
  }
}

TEST(SeededSharingTest, DerivedPointsLieOnThePolynomialOfTheKnownOnes) {
  const Field mersenne = Field::Mersenne127();
  for (auto [n, t] : {std::tuple{3, 1}, {5, 2}, {10, 4}, {15, 7}, {16, 7}, {4, 1}}) {
    CheckEveryDealerAndDegree(mersenne, n, t);
  }
  auto generic = Field::FromModulus((static_cast<u128>(1) << 126) + 7);  // not Mersenne
  ASSERT_TRUE(generic.ok());
  CheckEveryDealerAndDegree(*generic, 7, 3);
}

TEST(SeededSharingTest, PositionsAreTheCyclicOrderOfTheDealersPeers) {
  EXPECT_EQ(SeededPeer(3, 1, 5), 4);
  EXPECT_EQ(SeededPeer(3, 2, 5), 0);
  EXPECT_EQ(SeededPosition(3, 0, 5), 2);
  EXPECT_EQ(SeededPosition(3, 3, 5), 0);
}

}  // namespace
}  // namespace privauction
