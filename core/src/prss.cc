// Pseudo-random secret sharing (CDI05). See prss.h.
#include "privauction/prss.h"

#include <algorithm>
#include <bit>
#include <cstdio>
#include <string>
#include <utility>

namespace privauction {

namespace {

// PRF outputs expanded per EVP call and per accumulation pass; small enough to stay in L1.
constexpr size_t kChunk = 256;

std::string MaskHex(PartySet mask) {
  char buf[24];
  std::snprintf(buf, sizeof(buf), "0x%llx", static_cast<unsigned long long>(mask));
  return buf;
}

}  // namespace

std::vector<PartySet> Prss::Coalitions(int n, int t) {
  std::vector<PartySet> out;
  if (n < 0 || n > 64 || t < 0 || t > n) return out;
  if (t == 0) return {PartySet{0}};
  const PartySet universe = AllParties(n);
  PartySet x = AllParties(t);  // the numerically smallest t-subset
  out.reserve(static_cast<size_t>(CoalitionCount(n, t)));
  for (;;) {
    out.push_back(x);
    // Gosper's hack: the next larger integer with the same popcount.
    const PartySet c = x & (~x + 1);
    const PartySet r = x + c;
    if (r == 0) break;  // x was the top t bits of a 64-bit word
    x = (((r ^ x) >> 2) / c) | r;
    if ((x & ~universe) != 0) break;
  }
  return out;
}

uint64_t Prss::CoalitionCount(int n, int t) {
  if (n < 0 || t < 0 || t > n) return 0;
  t = std::min(t, n - t);
  u128 c = 1;
  for (int k = 0; k < t; ++k) c = c * static_cast<u128>(n - k) / static_cast<u128>(k + 1);
  return static_cast<uint64_t>(c);
}

Result<Prss> Prss::Create(const Shamir& shamir, int self, std::map<PartySet, Prg::Seed> keys,
                          PrfKind kind) {
  const int n = shamir.parties();
  const int t = shamir.threshold();
  const Field& f = shamir.field();
  auto wipe_keys = [&keys] {
    for (auto& [mask, key] : keys) SecureWipe(key.data(), key.size());
  };
  if (self < 0 || self >= n) {
    wipe_keys();
    return Status::InvalidArgument("Prss: party index " + std::to_string(self) +
                                   " outside [0, " + std::to_string(n) + ")");
  }
  const PartySet me = PartySet{1} << self;

  std::vector<PartySet> expected;
  for (PartySet c : Coalitions(n, t)) {
    if ((c & me) == 0) expected.push_back(c);
  }
  for (PartySet c : expected) {
    if (keys.find(c) == keys.end()) {
      wipe_keys();
      return Status::InvalidArgument("Prss: party " + std::to_string(self) +
                                     " has no key for coalition " + MaskHex(c) + " (expected " +
                                     std::to_string(expected.size()) + " keys, got " +
                                     std::to_string(keys.size()) + ")");
    }
  }
  if (keys.size() != expected.size()) {
    for (const auto& [mask, key] : keys) {
      if (!std::binary_search(expected.begin(), expected.end(), mask)) {
        const bool wrong_size = std::popcount(mask) != t || (mask & ~AllParties(n)) != 0;
        wipe_keys();
        return Status::InvalidArgument(
            "Prss: party " + std::to_string(self) + " got an extra key for " + MaskHex(mask) +
            (wrong_size ? " (not a coalition of t = " + std::to_string(t) + " of N = " +
                              std::to_string(n) + " parties)"
                        : " (a coalition containing the party itself)"));
      }
    }
  }

  Prss prss(f, n, t, self);
  prss.terms_.reserve(expected.size());
  const Fp x = shamir.Point(self);
  for (PartySet c : expected) {
    // f_T(x) = prod_{j in T} (x_j - x) / x_j: f_T(0) = 1, f_T(x_j) = 0 for j in T.
    Fp num = f.One();
    Fp den = f.One();
    for (int j : Members(c)) {
      const Fp xj = shamir.Point(j);
      num = f.Mul(num, f.Sub(xj, x));
      den = f.Mul(den, xj);
    }
    prss.terms_.push_back(Term{Prf(keys.at(c), kind), f.Mul(num, f.Inv(den))});
  }
  wipe_keys();
  return prss;
}

uint64_t Prss::prf_bytes() const {
  uint64_t sum = 0;
  for (const Term& term : terms_) sum += term.prf.output_bytes();
  return sum;
}

void Prss::RandomShares(uint64_t counter, size_t count, Fp* out) const {
  Fp tmp[kChunk];
  for (size_t base = 0; base < count; base += kChunk) {
    const size_t m = std::min(kChunk, count - base);
    Fp* dst = out + base;
    std::fill(dst, dst + m, field_.Zero());
    for (const Term& term : terms_) {
      term.prf.ExpandElements(field_, counter + base, m, tmp);
      for (size_t k = 0; k < m; ++k) dst[k] = field_.Add(dst[k], field_.Mul(tmp[k], term.weight));
    }
  }
  SecureWipe(tmp, sizeof(tmp));
}

void Prss::RandomIntegerShares(uint64_t counter, size_t count, int bits, Fp* out) const {
  u128 tmp[kChunk];
  for (size_t base = 0; base < count; base += kChunk) {
    const size_t m = std::min(kChunk, count - base);
    Fp* dst = out + base;
    std::fill(dst, dst + m, field_.Zero());
    for (const Term& term : terms_) {
      term.prf.ExpandIntegers(counter + base, m, bits, tmp);
      for (size_t k = 0; k < m; ++k) {
        dst[k] = field_.Add(dst[k], field_.Mul(field_.FromU128(tmp[k]), term.weight));
      }
    }
  }
  SecureWipe(tmp, sizeof(tmp));
}

namespace {

// sum_l c[l] * xp[l] for l < t, as an exact integer of up to 192 bits (lo + hi * 2^128), for
// c[l] < 2^127 and sum_l xp[l] < 2^64: word products and carries, reduced once by the caller.
struct Wide {
  u128 lo = 0;
  uint64_t hi = 0;
  void AddProduct(u128 c, uint64_t x) {
    const u128 p0 = static_cast<u128>(static_cast<uint64_t>(c)) * x;
    const u128 p1 = static_cast<u128>(static_cast<uint64_t>(c >> 64)) * x;  // < 2^127
    const u128 mid = p1 << 64;
    u128 s = lo + p0;
    hi += (s < p0 ? 1 : 0) + static_cast<uint64_t>(p1 >> 64);
    const u128 s2 = s + mid;
    hi += (s2 < mid ? 1 : 0);
    lo = s2;
  }
};

}  // namespace

void Prss::ZeroShares(uint64_t counter, size_t count, Fp* out) const {
  std::fill(out, out + count, field_.Zero());
  if (t_ == 0 || count == 0) return;
  const size_t t = static_cast<size_t>(t_);
  const uint64_t x = static_cast<uint64_t>(self_) + 1;
  // x^l for l = 1..t as words, while their sum stays below 2^63 (N <= 28 for every t < N / 2);
  // then sum_l PRF_l * x^l is one exact wide sum, reduced once. Otherwise Horner's rule in x.
  std::vector<uint64_t> xp(t);
  bool wide = field_.is_mersenne127();
  u128 sum = 0;
  for (size_t l = 0; l < t && wide; ++l) {
    const u128 v = l == 0 ? static_cast<u128>(x) : static_cast<u128>(xp[l - 1]) * x;
    sum += v;
    if (v >= (static_cast<u128>(1) << 63) || sum >= (static_cast<u128>(1) << 63)) wide = false;
    else xp[l] = static_cast<uint64_t>(v);
  }

  // Output k of this chunk uses PRF counters counter + k*t + (l - 1), l = 1..t: a contiguous
  // range per chunk of outputs. Term T adds w_T * sum_l PRF_l * x^l.
  const size_t per_chunk = std::max<size_t>(1, kChunk / t);
  Fp tmp[kChunk];
  for (size_t base = 0; base < count; base += per_chunk) {
    const size_t m = std::min(per_chunk, count - base);
    for (const Term& term : terms_) {
      term.prf.ExpandElements(field_, counter + base * t, m * t, tmp);
      for (size_t k = 0; k < m; ++k) {
        const Fp* c = tmp + k * t;
        Fp h;
        if (wide) {
          Wide acc;
          for (size_t l = 0; l < t; ++l) acc.AddProduct(c[l].v, xp[l]);
          h = Field::ReduceMersenne256(acc.lo, static_cast<u128>(acc.hi));
        } else {
          h = c[t - 1];
          for (size_t l = t - 1; l-- > 0;) h = field_.Add(field_.MulSmall(h, x), c[l]);
          h = field_.MulSmall(h, x);
        }
        out[base + k] = field_.Add(out[base + k], field_.Mul(h, term.weight));
      }
    }
  }
  SecureWipe(tmp, sizeof(tmp));
}

}  // namespace privauction
