// Shamir secret sharing (t, N) over a Field: a secret s is f(0) of a random polynomial f of
// degree t; party i (0-based) holds f(i + 1). Any t + 1 shares determine s; any t shares are
// uniformly distributed, independent of s. Secure against t < N/2 passive corruptions when used
// inside the engine (multiplication needs N >= 2t + 1).
//
// A Shamir object is immutable apart from an internal, mutex-guarded cache of Lagrange weights;
// it is safe to share between threads.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "privauction/field.h"
#include "privauction/random.h"
#include "privauction/status.h"

namespace privauction {

// A set of parties as a bitmask over party indices 0..N-1 (N <= 64).
using PartySet = uint64_t;

class Shamir {
 public:
  // Errors: n < 1 or n > 64; t < 0; n < 2t + 1; t = 0 unless allow_t0 (tests only: t = 0 gives
  // no privacy at all); the field has fewer than n nonzero points.
  static Result<Shamir> Create(const Field& field, int n, int t, bool allow_t0 = false);

  int parties() const { return n_; }
  int threshold() const { return t_; }
  const Field& field() const { return field_; }

  // Shares of `secret`, one per party, by Horner evaluation of a polynomial with coefficients
  // drawn from `rng`. `out` has room for parties() elements.
  void Share(Fp secret, Prg& rng, Fp* out) const;
  std::vector<Fp> Share(Fp secret, Prg& rng) const;
  // Shares of every secret, split by receiver: out[j][k] is party j's share of secrets[k] (a
  // fresh polynomial per secret). The scratch is wiped; `out` is the caller's to wipe.
  std::vector<std::vector<Fp>> ShareEach(const std::vector<Fp>& secrets, Prg& rng) const;
  // As Share, but with a polynomial of the given degree (degree >= 0, e.g. 2t for tests).
  void ShareWithDegree(Fp secret, int degree, Prg& rng, Fp* out) const;

  // Reconstruct f(0) from the shares of the parties in `set` (|set| >= t + 1; exactly the first
  // t + 1 members are used). shares[k] belongs to the k-th member of `set` in increasing order.
  Result<Fp> Reconstruct(PartySet set, const std::vector<Fp>& shares) const;

  // Lagrange weights at x = 0 for the members of `set` (in increasing order), cached.
  std::shared_ptr<const std::vector<Fp>> LagrangeAtZero(PartySet set) const;
  // Weights w_j over all N parties with sum_j w_j f(j + 1) = f(0) for any f of degree < N
  // (degree reduction after a multiplication).
  const std::vector<Fp>& RecombinationVector() const { return recombination_; }
  // For consistency checks: E[k][j] such that, for f of degree <= t, f(k + 1) = sum_j E[k][j] *
  // f(j + 1) over j = 0..t (the first t + 1 parties); rows k = t + 1 .. N - 1.
  const std::vector<std::vector<Fp>>& ExtrapolationMatrix() const { return extrapolation_; }
  // Party i's evaluation point (i + 1).
  Fp Point(int party) const { return field_.FromInt(party + 1); }

 private:
  Shamir(const Field& field, int n, int t);
  std::vector<Fp> ComputeLagrange(const std::vector<int>& members, Fp x) const;

  Field field_;
  int n_;
  int t_;
  std::vector<Fp> recombination_;
  std::vector<std::vector<Fp>> extrapolation_;
  mutable std::shared_ptr<std::mutex> mu_;
  mutable std::shared_ptr<std::map<PartySet, std::shared_ptr<const std::vector<Fp>>>> cache_;
};

// Members of a PartySet, increasing.
std::vector<int> Members(PartySet set);
inline PartySet AllParties(int n) { return n >= 64 ? ~PartySet{0} : (PartySet{1} << n) - 1; }

}  // namespace privauction
