#include "privauction/seeded_sharing.h"

#include <cassert>

namespace privauction {

namespace {

// Lagrange basis polynomials for the points xs, evaluated at x.
std::vector<Fp> LagrangeAt(const Field& f, const std::vector<Fp>& xs, Fp x) {
  std::vector<Fp> out(xs.size());
  for (size_t j = 0; j < xs.size(); ++j) {
    Fp num = f.One(), den = f.One();
    for (size_t m = 0; m < xs.size(); ++m) {
      if (m == j) continue;
      num = f.Mul(num, f.Sub(x, xs[m]));
      den = f.Mul(den, f.Sub(xs[j], xs[m]));
    }
    out[j] = f.Mul(num, f.Inv(den));
  }
  return out;
}

}  // namespace

SeededSharingMap MakeSeededSharingMap(const Shamir& shamir, int dealer, int degree,
                                      bool anchor_is_secret) {
  const Field& f = shamir.field();
  const int n = shamir.parties();
  assert(degree >= 0 && degree <= n - 1 && dealer >= 0 && dealer < n);
  const Fp zero = f.Zero(), own = shamir.Point(dealer);
  std::vector<Fp> known{anchor_is_secret ? zero : own};
  for (int k = 1; k <= degree; ++k) known.push_back(shamir.Point(SeededPeer(dealer, k, n)));
  std::vector<Fp> targets{anchor_is_secret ? own : zero};
  for (int k = degree + 1; k < n; ++k) targets.push_back(shamir.Point(SeededPeer(dealer, k, n)));
  SeededSharingMap map{dealer, degree, anchor_is_secret, {}};
  for (const Fp& x : targets) map.weights.push_back(LagrangeAt(f, known, x));
  return map;
}

void ApplySeededSharing(const Field& f, const SeededSharingMap& map, Fp anchor, const Fp* seeded,
                        Fp* derived) {
  for (size_t r = 0; r < map.weights.size(); ++r) {
    const std::vector<Fp>& w = map.weights[r];
    Fp v = f.Mul(w[0], anchor);
    for (int c = 0; c < map.degree; ++c) v = f.Add(v, f.Mul(w[1 + c], seeded[c]));
    derived[r] = v;
  }
}

}  // namespace privauction
