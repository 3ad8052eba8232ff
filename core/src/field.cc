// GF(p): construction and checks (via GMP mpz), the non-inline arithmetic, and the generic-prime
// multiplication (via GMP's mpn layer).

#include "privauction/field.h"

#include <gmp.h>

#include <algorithm>
#include <cassert>
#include <cstring>
#include <string>

namespace privauction {

// GMP limbs are 64 bits on amd64 and arm64, 32 bits on armhf; u128 values move to and from limbs
// through ToLimbs / FromLimbs, so both work.
static_assert(GMP_NAIL_BITS == 0, "field.cc assumes GMP limbs without nails");
static_assert(GMP_NUMB_BITS == 64 || GMP_NUMB_BITS == 32, "field.cc assumes 32- or 64-bit limbs");

namespace {

constexpr u128 kOne = 1;
constexpr u128 kMersenne127 = (kOne << 127) - 1;
constexpr int kLimbBits = GMP_NUMB_BITS;
constexpr int kLimbs = 128 / kLimbBits;  // limbs of one u128
constexpr mp_limb_t kLimbLow = GMP_NUMB_MAX >> 1;  // all but a limb's top bit

// x as kLimbs little-endian limbs.
void ToLimbs(u128 x, mp_limb_t* out) {
  for (int i = 0; i < kLimbs; ++i) out[i] = static_cast<mp_limb_t>(x >> (i * kLimbBits));
}

// n <= kLimbs little-endian limbs as a u128.
u128 FromLimbs(const mp_limb_t* limbs, int n) {
  u128 r = 0;
  for (int i = n; i-- > 0;) r = (r << kLimbBits) | limbs[i];
  return r;
}

// The number of limbs of a nonzero divisor, without leading zero limbs (mpn_tdiv_qr needs them).
mp_size_t DivisorLimbs(const mp_limb_t* d) {
  mp_size_t n = kLimbs;
  while (n > 1 && d[n - 1] == 0) --n;
  return n;
}

// (x[0..xn) mod p), for p < 2^127 and xn >= kLimbs.
u128 ModLimbs(const mp_limb_t* x, mp_size_t xn, u128 p) {
  mp_limb_t d[kLimbs];
  ToLimbs(p, d);
  const mp_size_t dn = DivisorLimbs(d);
  mp_limb_t q[2 * kLimbs + 1];
  mp_limb_t r[kLimbs] = {};
  mpn_tdiv_qr(q, r, 0, x, xn, d, dn);
  return FromLimbs(r, static_cast<int>(dn));
}

// Owns an mpz_t.
class Mpz {
 public:
  Mpz() { mpz_init(z_); }
  ~Mpz() { mpz_clear(z_); }
  Mpz(const Mpz&) = delete;
  Mpz& operator=(const Mpz&) = delete;
  mpz_ptr get() { return z_; }
  mpz_srcptr get() const { return z_; }

 private:
  mpz_t z_;
};

void SetU128(mpz_ptr z, u128 x) {
  mp_limb_t limbs[kLimbs];
  ToLimbs(x, limbs);
  mpz_import(z, kLimbs, -1, sizeof(mp_limb_t), 0, 0, limbs);
}

// z must be in [0, 2^128).
u128 GetU128(mpz_srcptr z) {
  assert(mpz_sgn(z) >= 0 && mpz_sizeinbase(z, 2) <= 128);
  mp_limb_t limbs[kLimbs];
  for (int i = 0; i < kLimbs; ++i) limbs[i] = mpz_getlimbn(z, i);  // 0 beyond z's size
  return FromLimbs(limbs, kLimbs);
}

int BitLength(u128 x) {
  const uint64_t hi = static_cast<uint64_t>(x >> 64), lo = static_cast<uint64_t>(x);
  if (hi != 0) return 128 - __builtin_clzll(hi);
  if (lo != 0) return 64 - __builtin_clzll(lo);
  return 0;
}

std::string U128ToDecimal(u128 x) {
  if (x == 0) return "0";
  std::string s;
  while (x != 0) {
    s.push_back(static_cast<char>('0' + static_cast<int>(x % 10)));
    x /= 10;
  }
  std::reverse(s.begin(), s.end());
  return s;
}

// Squares a n times in GF(2^127 - 1).
Fp SquareMersenneN(Fp a, int n) {
  for (int i = 0; i < n; ++i) a = Field::MulMersenne127(a, a);
  return a;
}

}  // namespace

Field::Field(u128 p)
    : p_(p),
      mersenne_(p == kMersenne127),
      bits_(BitLength(p)),
      bytes_(static_cast<size_t>((BitLength(p) + 7) / 8)) {}

Field Field::Mersenne127() { return Field(kMersenne127); }

Result<Field> Field::FromModulus(u128 p) {
  if (p < 3) return Status::InvalidArgument("field modulus must be at least 3");
  if (p > kMersenne127) return Status::InvalidArgument("field modulus must be below 2^127");
  if (p != kMersenne127) {
    Mpz z;
    SetU128(z.get(), p);
    if (mpz_probab_prime_p(z.get(), 40) == 0) {
      return Status::InvalidArgument("field modulus is not prime");
    }
  }
  return Field(p);
}

Result<Field> Field::FromString(const std::string& prime) {
  std::string digits = prime;
  int base = 10;
  if (digits.size() >= 2 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
    digits = digits.substr(2);
    base = 16;
  }
  // mpz_set_str skips white space and accepts signs in some positions, so check the digits here.
  if (digits.empty()) {
    return Status::InvalidArgument("field modulus is not a decimal or 0x-hex number");
  }
  for (char c : digits) {
    const bool ok = base == 10 ? (c >= '0' && c <= '9')
                               : ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') ||
                                  (c >= 'A' && c <= 'F'));
    if (!ok) return Status::InvalidArgument("field modulus is not a decimal or 0x-hex number");
  }
  Mpz z;
  if (mpz_set_str(z.get(), digits.c_str(), base) != 0) {
    return Status::InvalidArgument("field modulus is not a decimal or 0x-hex number");
  }
  if (mpz_cmp_ui(z.get(), 3) < 0) return Status::InvalidArgument("field modulus must be at least 3");
  if (mpz_sizeinbase(z.get(), 2) > 127) {
    return Status::InvalidArgument("field modulus must be below 2^127");
  }
  return FromModulus(GetU128(z.get()));
}

std::string Field::ToDecimal() const { return U128ToDecimal(p_); }

Status Field::CheckComparisonParams(int ell, int kappa) const {
  if (ell < 1) {
    return Status::InvalidArgument("comparison bit length ell must be >= 1, got " +
                                   std::to_string(ell));
  }
  if (kappa < 1) {
    return Status::InvalidArgument("statistical security kappa must be >= 1, got " +
                                   std::to_string(kappa));
  }
  const int64_t k = static_cast<int64_t>(ell) + kappa + 2;
  // p < 2^127, so k >= 127 can never be met; otherwise compare p > 2^k exactly.
  if (k >= 127 || p_ <= (kOne << k)) {
    return Status::InvalidArgument(
        "field too small for comparisons: need p > 2^(ell+kappa+2) = 2^" + std::to_string(k) +
        " for ell=" + std::to_string(ell) + ", kappa=" + std::to_string(kappa) + "; p has " +
        std::to_string(bits_) + " bits");
  }
  if (p_ % 4 != 3) {
    return Status::InvalidArgument(
        "comparisons need p = 3 mod 4 (random bits by the square trick); p = " +
        std::to_string(static_cast<int>(p_ % 4)) + " mod 4");
  }
  return Status::Ok();
}

Fp Field::Pow(Fp a, u128 e) const {
  // Left-to-right square and multiply; branches only on the (public) exponent.
  Fp r = One();
  for (int i = BitLength(e) - 1; i >= 0; --i) {
    r = Mul(r, r);
    if ((e >> i) & 1) r = Mul(r, a);
  }
  return r;
}

namespace {
// a^(2^125 - 1) mod 2^127 - 1 by an addition chain; x_n denotes a^(2^n - 1).
Fp PowTwo125Minus1(Fp a) {
  const Fp x1 = a;
  const Fp x2 = Field::MulMersenne127(SquareMersenneN(x1, 1), x1);
  const Fp x4 = Field::MulMersenne127(SquareMersenneN(x2, 2), x2);
  const Fp x8 = Field::MulMersenne127(SquareMersenneN(x4, 4), x4);
  const Fp x16 = Field::MulMersenne127(SquareMersenneN(x8, 8), x8);
  const Fp x32 = Field::MulMersenne127(SquareMersenneN(x16, 16), x16);
  Fp t = Field::MulMersenne127(SquareMersenneN(x32, 32), x32);  // x64
  t = Field::MulMersenne127(SquareMersenneN(t, 32), x32);       // x96
  t = Field::MulMersenne127(SquareMersenneN(t, 16), x16);       // x112
  t = Field::MulMersenne127(SquareMersenneN(t, 8), x8);         // x120
  t = Field::MulMersenne127(SquareMersenneN(t, 4), x4);         // x124
  return Field::MulMersenne127(SquareMersenneN(t, 1), x1);      // x125
}
}  // namespace

Fp Field::Inv(Fp a) const {
  assert(a.v != 0 && a.v < p_);
  // Fermat: a^(p-2). Data-independent control flow, unlike an extended gcd.
  // For 2^127 - 1: p - 2 = 2^127 - 3 = (2^125 - 1) * 4 + 1.
  if (mersenne_) return MulMersenne127(SquareMersenneN(PowTwo125Minus1(a), 2), a);
  return Pow(a, p_ - 2);
}

Fp Field::PowP34(Fp a) const {
  if (mersenne_) return PowTwo125Minus1(a);  // (p - 3) / 4 = 2^125 - 1
  return Pow(a, (p_ - 3) / 4);
}

Result<Fp> Field::Sqrt(Fp a) const {
  if (p_ % 4 != 3) return Status::FailedPrecondition("square roots need p = 3 mod 4");
  const Fp r = Pow(a, (p_ + 1) / 4);
  if (Mul(r, r) != a) return Status::InvalidArgument("not a square");
  const Fp neg = Neg(r);
  return neg.v < r.v ? neg : r;
}

Fp Field::FromU128(u128 x) const {
  if (mersenne_) {
    u128 s = (x & kMersenne127) + (x >> 127);  // < 2^127 + 1
    if (s >= kMersenne127) s -= kMersenne127;
    return Fp{s};
  }
  return Fp{x >= p_ ? x % p_ : x};
}

Fp Field::FromI128(i128 x) const {
  if (x >= 0) return FromU128(static_cast<u128>(x));
  // |x| without overflow at the minimum.
  const u128 mag = static_cast<u128>(0) - static_cast<u128>(x);
  return Neg(FromU128(mag));
}

Fp Field::FromInt(int64_t x) const { return FromI128(static_cast<i128>(x)); }

i128 Field::ToSigned(Fp a) const {
  assert(a.v < p_);
  // p is odd: [0, (p-1)/2] stay, ((p-1)/2, p) go to a - p.
  if (a.v <= p_ / 2) return static_cast<i128>(a.v);
  return -static_cast<i128>(p_ - a.v);
}

Fp Field::PowerOfTwo(int k) const {
  assert(k >= 0 && k < 256);
  if (k < 127) {
    const Fp r = FromU128(kOne << k);
    return r;
  }
  Fp r = FromU128(kOne << 126);
  for (int i = 126; i < k; ++i) r = Add(r, r);
  return r;
}

Fp Field::FromUniform256(const uint8_t* bytes32) const {
  const u128 low = LoadLittleEndian128(bytes32);
  const u128 high = LoadLittleEndian128(bytes32 + 16);
  if (mersenne_) {
    // ReduceMersenne256 needs high < 2^127: high * 2^128 = (high mod p) * 2^128 (mod p).
    return ReduceMersenne256(low, FromU128(high).v);
  }
  mp_limb_t x[2 * kLimbs];
  ToLimbs(low, x);
  ToLimbs(high, x + kLimbs);
  return Fp{ModLimbs(x, 2 * kLimbs, p_)};
}

void Field::Serialize(Fp a, uint8_t* out) const {
  if (bytes_ == 16) return StoreLittleEndian128(a.v, out);
  u128 v = a.v;
  for (size_t i = 0; i < bytes_; ++i) {
    out[i] = static_cast<uint8_t>(v);
    v >>= 8;
  }
}

Result<Fp> Field::Deserialize(const uint8_t* in) const {
  u128 v = 0;
  if (bytes_ == 16) {
    v = LoadLittleEndian128(in);
  } else {
    for (size_t i = bytes_; i-- > 0;) v = (v << 8) | in[i];
  }
  if (v >= p_) return Status::DataLoss("field element out of range");
  return Fp{v};
}

Fp Field::MulGeneric(Fp a, Fp b) const {
  mp_limb_t x[kLimbs], y[kLimbs];
  ToLimbs(a.v, x);
  ToLimbs(b.v, y);
  mp_limb_t prod[2 * kLimbs];
  mpn_mul_n(prod, x, y, kLimbs);
  return Fp{ModLimbs(prod, 2 * kLimbs, p_)};
}

Fp Field::MulMersenne127Gmp(Fp a, Fp b) {
  mp_limb_t x[kLimbs], y[kLimbs];
  ToLimbs(a.v, x);
  ToLimbs(b.v, y);
  mp_limb_t prod[2 * kLimbs];
  mpn_mul_n(prod, x, y, kLimbs);  // < 2^254
  // prod = A * 2^127 + B, A = prod >> 127 (< 2^127), B = prod mod 2^127; A + B = prod (mod p).
  constexpr int kSkip = 127 / kLimbBits, kBits = 127 % kLimbBits;  // 1 limb + 63 bits, or 3 + 31
  mp_limb_t hi[2 * kLimbs];
  mpn_rshift(hi, prod + kSkip, 2 * kLimbs - kSkip, kBits);  // hi[kLimbs..] == 0
  mp_limb_t lo[kLimbs];
  for (int i = 0; i < kLimbs; ++i) lo[i] = prod[i];
  lo[kLimbs - 1] &= kLimbLow;
  mp_limb_t s[kLimbs];
  mpn_add_n(s, hi, lo, kLimbs);  // < 2^128, no carry out
  // Fold bit 127 once more: s = (s mod 2^127) + (s >> 127) <= 2^127.
  const mp_limb_t top = s[kLimbs - 1] >> (kLimbBits - 1);
  s[kLimbs - 1] &= kLimbLow;
  mpn_add_1(s, s, kLimbs, top);
  mp_limb_t p[kLimbs];
  ToLimbs(kMersenne127, p);
  if (mpn_cmp(s, p, kLimbs) >= 0) mpn_sub_n(s, s, p, kLimbs);
  return Fp{FromLimbs(s, kLimbs)};
}

}  // namespace privauction
