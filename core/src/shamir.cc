// Shamir secret sharing over a prime field. See shamir.h.
#include "privauction/shamir.h"

#include <array>
#include <bit>
#include <string>
#include <utility>

namespace privauction {

std::vector<int> Members(PartySet set) {
  std::vector<int> out;
  out.reserve(static_cast<size_t>(std::popcount(set)));
  while (set != 0) {
    out.push_back(std::countr_zero(set));
    set &= set - 1;
  }
  return out;
}

Shamir::Shamir(const Field& field, int n, int t)
    : field_(field),
      n_(n),
      t_(t),
      mu_(std::make_shared<std::mutex>()),
      cache_(std::make_shared<std::map<PartySet, std::shared_ptr<const std::vector<Fp>>>>()) {
  std::vector<int> all(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) all[static_cast<size_t>(i)] = i;
  recombination_ = ComputeLagrange(all, field_.Zero());

  const std::vector<int> first(all.begin(), all.begin() + (t + 1));
  for (int k = t + 1; k < n; ++k) extrapolation_.push_back(ComputeLagrange(first, Point(k)));
}

Result<Shamir> Shamir::Create(const Field& field, int n, int t, bool allow_t0) {
  if (n < 1 || n > 64) {
    return Status::InvalidArgument("Shamir: the number of parties N = " + std::to_string(n) +
                                   " must be in [1, 64]");
  }
  if (t < 0) {
    return Status::InvalidArgument("Shamir: the threshold t = " + std::to_string(t) +
                                   " must be non-negative");
  }
  if (t == 0 && !allow_t0) {
    return Status::InvalidArgument(
        "Shamir: threshold t = 0 gives no privacy (every party holds every secret in the "
        "clear); t >= 1 needs N >= 3 parties (N >= 2t + 1): add a helper peer");
  }
  if (n < 2 * t + 1) {
    return Status::InvalidArgument("Shamir: N = " + std::to_string(n) +
                                   " parties cannot tolerate threshold t = " + std::to_string(t) +
                                   " (need N >= 2t + 1 = " + std::to_string(2 * t + 1) + ")");
  }
  if (field.modulus() - 1 < static_cast<u128>(n)) {
    return Status::InvalidArgument("Shamir: the field GF(" + field.ToDecimal() + ") has fewer than N = " +
                                   std::to_string(n) + " nonzero evaluation points");
  }
  return Shamir(field, n, t);
}

void Shamir::Share(Fp secret, Prg& rng, Fp* out) const { ShareWithDegree(secret, t_, rng, out); }

std::vector<Fp> Shamir::Share(Fp secret, Prg& rng) const {
  std::vector<Fp> out(static_cast<size_t>(n_));
  Share(secret, rng, out.data());
  return out;
}

std::vector<std::vector<Fp>> Shamir::ShareEach(const std::vector<Fp>& secrets, Prg& rng) const {
  std::vector<std::vector<Fp>> out(static_cast<size_t>(n_), std::vector<Fp>(secrets.size()));
  std::vector<Fp> shares(static_cast<size_t>(n_));
  for (size_t k = 0; k < secrets.size(); ++k) {
    Share(secrets[k], rng, shares.data());
    for (int j = 0; j < n_; ++j) out[j][k] = shares[j];
  }
  SecureWipe(shares.data(), shares.size() * sizeof(Fp));
  return out;
}

void Shamir::ShareWithDegree(Fp secret, int degree, Prg& rng, Fp* out) const {
  assert(degree >= 0);
  // coeff[0] = secret, coeff[1..degree] uniformly random.
  constexpr int kInline = 64;
  std::array<Fp, kInline + 1> inline_coeff;
  std::vector<Fp> heap_coeff;
  Fp* coeff = inline_coeff.data();
  if (degree > kInline) {
    heap_coeff.resize(static_cast<size_t>(degree) + 1);
    coeff = heap_coeff.data();
  }
  coeff[0] = secret;
  for (int k = 1; k <= degree; ++k) coeff[k] = rng.RandomElement(field_);

  for (int i = 0; i < n_; ++i) {
    const Fp x = Point(i);
    Fp acc = coeff[degree];
    for (int k = degree - 1; k >= 0; --k) acc = field_.Add(field_.Mul(acc, x), coeff[k]);
    out[i] = acc;
  }
  SecureWipe(coeff, sizeof(Fp) * (static_cast<size_t>(degree) + 1));
}

Result<Fp> Shamir::Reconstruct(PartySet set, const std::vector<Fp>& shares) const {
  const int members = std::popcount(set);
  if ((set & ~AllParties(n_)) != 0) {
    return Status::InvalidArgument("Shamir::Reconstruct: the party set names parties >= N = " +
                                   std::to_string(n_));
  }
  if (static_cast<size_t>(members) != shares.size()) {
    return Status::InvalidArgument("Shamir::Reconstruct: " + std::to_string(shares.size()) +
                                   " shares for a set of " + std::to_string(members) +
                                   " parties");
  }
  if (members < t_ + 1) {
    return Status::InvalidArgument("Shamir::Reconstruct: " + std::to_string(members) +
                                   " shares, need at least t + 1 = " + std::to_string(t_ + 1));
  }
  // The first t + 1 members of the set.
  PartySet first = 0;
  PartySet rest = set;
  for (int k = 0; k <= t_; ++k) {
    const PartySet low = rest & (~rest + 1);
    first |= low;
    rest &= rest - 1;
  }
  const auto weights = LagrangeAtZero(first);
  Fp acc = field_.Zero();
  for (int k = 0; k <= t_; ++k) {
    acc = field_.Add(acc, field_.Mul((*weights)[static_cast<size_t>(k)],
                                     shares[static_cast<size_t>(k)]));
  }
  return acc;
}

std::shared_ptr<const std::vector<Fp>> Shamir::LagrangeAtZero(PartySet set) const {
  {
    std::lock_guard<std::mutex> lock(*mu_);
    auto it = cache_->find(set);
    if (it != cache_->end()) return it->second;
  }
  // Computed outside the lock; if another thread got there first, its entry wins (same value).
  auto weights = std::make_shared<const std::vector<Fp>>(ComputeLagrange(Members(set), field_.Zero()));
  std::lock_guard<std::mutex> lock(*mu_);
  return cache_->emplace(set, std::move(weights)).first->second;
}

// Lagrange basis polynomials for the points members[j] + 1, evaluated at x:
//   L_j(x) = prod_{m != j} (x - x_m) / (x_j - x_m).
std::vector<Fp> Shamir::ComputeLagrange(const std::vector<int>& members, Fp x) const {
  const size_t k = members.size();
  std::vector<Fp> out(k);
  for (size_t j = 0; j < k; ++j) {
    const Fp xj = Point(members[j]);
    Fp num = field_.One();
    Fp den = field_.One();
    for (size_t m = 0; m < k; ++m) {
      if (m == j) continue;
      const Fp xm = Point(members[m]);
      num = field_.Mul(num, field_.Sub(x, xm));
      den = field_.Mul(den, field_.Sub(xj, xm));
    }
    out[j] = field_.Mul(num, field_.Inv(den));
  }
  return out;
}

}  // namespace privauction
