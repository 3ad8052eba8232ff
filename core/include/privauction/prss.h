// Pseudo-random secret sharing (Cramer, Damgard, Ishai, TCC 2005): random Shamir sharings of
// degree t and zero sharings of degree 2t without any communication, after a one-time key set-up.
//
// For every set T of t parties (a possible coalition) there is a key r_T known exactly to the
// N - t parties outside T. Party i's share of a random value is
//     sum over T not containing i of  PRF(r_T, c) * f_T(i + 1),
// where f_T has degree t, f_T(0) = 1 and f_T(j + 1) = 0 for j in T. A coalition T' of t parties
// misses the key r_{T'}, so the shared value is pseudo-random to it. Zero sharings add
// sum over T, l = 1..t of PRF(r_T, c, l) * x^l * f_T(x), which vanishes at 0 and has degree 2t.
//
// Cost: each party evaluates C(N - 1, t) PRFs per element; this grows fast with N (see
// bench/prss_bench.cc), so the engine falls back to interactive random sharing for large C(N, t).
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "privauction/field.h"
#include "privauction/random.h"
#include "privauction/shamir.h"
#include "privauction/status.h"

namespace privauction {

class Prss {
 public:
  // keys: for every coalition T (|T| = t, self not in T), the key of T. Keyed by the bitmask of
  // T. Errors: missing or extra keys. `kind`: the PRF of every key (random.h).
  static Result<Prss> Create(const Shamir& shamir, int self, std::map<PartySet, Prg::Seed> keys,
                             PrfKind kind = PrfKind::kAes128);

  // All coalitions T of size t (bitmasks), in increasing order.
  static std::vector<PartySet> Coalitions(int n, int t);
  // The number of coalitions, C(n, t), and the number of keys each party holds, C(n - 1, t).
  static uint64_t CoalitionCount(int n, int t);

  // Party self's shares of `count` pseudo-random values (degree t), using PRF counters
  // [counter, counter + count). All parties must call with the same counter range.
  void RandomShares(uint64_t counter, size_t count, Fp* out) const;
  // Party self's shares of `count` pseudo-random *integers* (Damgard-Thorbek / Catrina-de Hoogh
  // PRandInt): each coalition contributes a uniform integer in [0, 2^bits), so the shared value
  // is an integer in [0, C(N, t) * 2^bits) and, to any coalition, uniform on a window of 2^bits
  // values. PRF counters [counter, counter + count).
  void RandomIntegerShares(uint64_t counter, size_t count, int bits, Fp* out) const;
  // Party self's shares of `count` degree-2t sharings of zero, PRF counters
  // [counter, counter + count * t).
  void ZeroShares(uint64_t counter, size_t count, Fp* out) const;
  // How many PRF counters a call consumes.
  static uint64_t RandomCounters(size_t count) { return count; }
  uint64_t ZeroCounters(size_t count) const { return count * static_cast<uint64_t>(t_); }
  // PRF keystream bytes drawn so far over all keys (Prf::output_bytes): per value, C(N - 1, t)
  // keys times 16 bytes (GF(2^127 - 1), integers) or 32 (other fields); t times that per zero.
  uint64_t prf_bytes() const;

 private:
  struct Term {
    Prf prf;
    Fp weight;  // f_T(self + 1)
  };
  Prss(const Field& field, int n, int t, int self) : field_(field), n_(n), t_(t), self_(self) {}

  Field field_;
  int n_, t_, self_;
  std::vector<Term> terms_;
};

}  // namespace privauction
