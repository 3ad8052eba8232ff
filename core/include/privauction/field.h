// The prime field GF(p) that all shares live in.
//
// Default p = 2^127 - 1 (a Mersenne prime: reduction is shifts and adds; p = 3 mod 4, so a square
// root is one exponentiation). Any other prime 2 < p < 2^127 can be chosen at start-up; it is
// checked with GMP (mpz_probab_prime_p) and general primes use GMP's mpn layer for reduction.
// A Field is an immutable value: pass it by const reference, never through a global.
//
// Elements are plain values in [0, p). Nothing here is secret-dependent in control flow except
// the data-independent reduction branches; the field carries no secrets itself.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "privauction/status.h"
#include "privauction/uint128.h"

namespace privauction {

// A field element, always reduced into [0, p).
struct Fp {
  u128 v = 0;
  friend bool operator==(Fp a, Fp b) = default;
};

class Field {
 public:
  // The default field GF(2^127 - 1).
  static Field Mersenne127();
  // A field of the given prime, written in decimal or 0x-hex. Errors: not a number, not prime,
  // p < 3, or p >= 2^127.
  static Result<Field> FromString(const std::string& prime);
  static Result<Field> FromModulus(u128 p);

  u128 modulus() const { return p_; }
  bool is_mersenne127() const { return mersenne_; }
  int bits() const { return bits_; }              // bit length of p
  size_t byte_width() const { return bytes_; }    // fixed serialised width of one element
  std::string ToDecimal() const;                  // p in decimal, for configs and session set-up

  // Masked comparisons of signed ell-bit values with statistical security kappa need
  // p > 2^(ell + kappa + 2); random bits by the square trick need p = 3 mod 4.
  Status CheckComparisonParams(int ell, int kappa) const;

  Fp Zero() const { return Fp{0}; }
  Fp One() const { return Fp{1}; }

  Fp Add(Fp a, Fp b) const {
    u128 s = a.v + b.v;  // < 2^128 since a, b < p < 2^127
    if (s >= p_) s -= p_;
    return Fp{s};
  }
  Fp Sub(Fp a, Fp b) const { return Fp{a.v >= b.v ? a.v - b.v : a.v + (p_ - b.v)}; }
  Fp Neg(Fp a) const { return Fp{a.v == 0 ? 0 : p_ - a.v}; }
  Fp Mul(Fp a, Fp b) const { return mersenne_ ? MulMersenne127(a, b) : MulGeneric(a, b); }
  Fp Square(Fp a) const { return Mul(a, a); }
  // a * b for a word b < min(p, 2^64): two word products instead of four in GF(2^127 - 1).
  Fp MulSmall(Fp a, uint64_t b) const {
    return mersenne_ ? MulMersenne127Small(a, b) : MulGeneric(a, Fp{static_cast<u128>(b)});
  }
  // a^e for any e >= 0 (0^0 = 1).
  Fp Pow(Fp a, u128 e) const;
  // Multiplicative inverse; a must be nonzero (checked with assert; callers check first).
  Fp Inv(Fp a) const;
  // A square root r with r^2 = a, if a is a square; needs p = 3 mod 4 (otherwise FailedPrecondition).
  // Returns the root r with r < p - r (the "smaller" of the two), so the choice is canonical.
  Result<Fp> Sqrt(Fp a) const;
  // a^((p - 3) / 4), for p = 3 mod 4: for a nonzero square a, one of the two values +-a^(-1/2).
  // An addition chain for 2^127 - 1 (124 squarings, 11 multiplications).
  Fp PowP34(Fp a) const;

  // Embeddings of integers: negative values map to p - |x|. |x| must be < p.
  Fp FromInt(int64_t x) const;
  Fp FromI128(i128 x) const;
  Fp FromU128(u128 x) const;  // reduced mod p
  // Centred lift: the integer in (-p/2, p/2] congruent to a.
  i128 ToSigned(Fp a) const;
  // 2^k mod p, for 0 <= k < 256.
  Fp PowerOfTwo(int k) const;

  // Reduce a uniformly random 256-bit string (32 bytes, little-endian) mod p: statistically
  // uniform on GF(p) within 2^-128. Used by PRGs and the PRSS.
  Fp FromUniform256(const uint8_t* bytes32) const;

  // Fixed-width little-endian serialisation (byte_width() bytes).
  void Serialize(Fp a, uint8_t* out) const;
  // Rejects values >= p with DataLoss (never prints the value).
  Result<Fp> Deserialize(const uint8_t* in) const;

  // The two multiplication paths for p = 2^127 - 1, exposed for tests and benchmarks.
  static Fp MulMersenne127(Fp a, Fp b) {
    const uint64_t a0 = static_cast<uint64_t>(a.v), a1 = static_cast<uint64_t>(a.v >> 64);
    const uint64_t b0 = static_cast<uint64_t>(b.v), b1 = static_cast<uint64_t>(b.v >> 64);
    const u128 lo = static_cast<u128>(a0) * b0;
    const u128 m1 = static_cast<u128>(a0) * b1;
    const u128 m2 = static_cast<u128>(a1) * b0;
    const u128 hi = static_cast<u128>(a1) * b1;
    // full product = hi * 2^128 + (m1 + m2) * 2^64 + lo, with a1, b1 < 2^63.
    const u128 mid = m1 + m2;  // < 2^128
    u128 low128 = lo + (mid << 64);
    u128 high128 = hi + (mid >> 64) + (low128 < lo ? 1 : 0);
    return ReduceMersenne256(low128, high128);
  }
  static Fp MulMersenne127Gmp(Fp a, Fp b);
  static Fp MulMersenne127Small(Fp a, uint64_t b) {
    const uint64_t a0 = static_cast<uint64_t>(a.v), a1 = static_cast<uint64_t>(a.v >> 64);
    const u128 lo = static_cast<u128>(a0) * b;
    const u128 hi = static_cast<u128>(a1) * b;  // < 2^127 since a1 < 2^63
    // product = hi * 2^64 + lo < 2^191
    const u128 low128 = lo + (hi << 64);
    const u128 high128 = (hi >> 64) + (low128 < lo ? 1 : 0);
    return ReduceMersenne256(low128, high128);
  }
  // x = high * 2^128 + low, with x < 2^255; returns x mod (2^127 - 1).
  static Fp ReduceMersenne256(u128 low, u128 high) {
    constexpr u128 kP = (static_cast<u128>(1) << 127) - 1;
    // x = A * 2^127 + B with B = low mod 2^127, A = x >> 127 = (high << 1) | (low >> 127).
    u128 b = low & kP;
    u128 a = (high << 1) | (low >> 127);  // < 2^128 because high < 2^127
    u128 s = (a & kP) + (a >> 127) + b;   // < 2^128
    s = (s & kP) + (s >> 127);
    if (s >= kP) s -= kP;
    return Fp{s};
  }

 private:
  explicit Field(u128 p);
  Fp MulGeneric(Fp a, Fp b) const;

  u128 p_;
  bool mersenne_;
  int bits_;
  size_t bytes_;
};

}  // namespace privauction
