// 128-bit integers for the field and the plaintext auction: privauction::u128 and i128.
//
// Where the compiler has __int128 (amd64, arm64) u128 and i128 are the native unsigned __int128
// and __int128, at zero cost. 32-bit ARM compilers (armhf) have none; there, or when the build
// defines PRIVAUCTION_PORTABLE_INT128 (CMake option of the same name, which forces it on amd64
// too so the path is built and tested here), they are the value classes Uint128Portable and
// Int128Portable below. Both classes are always compiled, whatever u128 is, so a test can check
// them against the native types.
//
// The classes behave like the native types for everything the code base uses: two's complement
// words that wrap mod 2^128, + - * / % (signed / and % truncate towards zero), << >> (>> of an
// i128 is arithmetic), & | ^ ~, comparisons, compound assignment, ++ and --. Built-in integers
// convert to them implicitly (signed ones sign-extend), i128 converts to u128 implicitly (so mixed
// expressions are unsigned, as with the native types), and every other conversion, to a built-in
// integer (truncating) or from u128 to i128, is explicit (static_cast). The 64x64->128 product is
// formed from 32-bit halves; no __int128 and no 128-bit compiler helper is used.
//
// Threading: plain values. Errors: as with the native types, division by zero and shift counts
// outside [0, 128) are the caller's bug (division by zero asserts; a count >= 128 gives 0, or the
// sign for >> of a negative i128).
#pragma once

#include <bit>
#include <cassert>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace privauction {

class Int128Portable;

namespace int128_internal {

template <typename T>
inline constexpr bool kIsBuiltinInt = std::is_integral_v<T> && sizeof(T) <= sizeof(uint64_t);

// The 128-bit product of two 64-bit words, from four 32x32->64 products.
constexpr void Mul64x64(uint64_t a, uint64_t b, uint64_t* hi, uint64_t* lo) {
  constexpr uint64_t kMask32 = 0xffffffffULL;
  const uint64_t a0 = a & kMask32, a1 = a >> 32, b0 = b & kMask32, b1 = b >> 32;
  const uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
  const uint64_t mid = (p00 >> 32) + (p01 & kMask32) + (p10 & kMask32);  // < 3 * 2^32
  *lo = (mid << 32) | (p00 & kMask32);
  *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
}

}  // namespace int128_internal

// Unsigned 128-bit integer as two 64-bit words.
class Uint128Portable {
 public:
  constexpr Uint128Portable() = default;
  // Implicit, like the built-in integer conversions: signed values sign-extend (mod 2^128).
  template <typename T, std::enable_if_t<int128_internal::kIsBuiltinInt<T>, int> = 0>
  constexpr Uint128Portable(T x) : lo_(static_cast<uint64_t>(x)) {  // NOLINT(runtime/explicit)
    if constexpr (std::is_signed_v<T>) hi_ = x < 0 ? ~uint64_t{0} : 0;
  }
  // The same bits (mod 2^128), implicit as for the native types.
  constexpr Uint128Portable(const Int128Portable& x);  // NOLINT(runtime/explicit)

  static constexpr Uint128Portable FromWords(uint64_t hi, uint64_t lo) {
    Uint128Portable r;
    r.hi_ = hi;
    r.lo_ = lo;
    return r;
  }
  constexpr uint64_t hi() const { return hi_; }
  constexpr uint64_t lo() const { return lo_; }

  // To a built-in integer: the low bits (mod 2^bits); to bool: nonzero.
  template <typename T, std::enable_if_t<int128_internal::kIsBuiltinInt<T>, int> = 0>
  explicit constexpr operator T() const {
    if constexpr (std::is_same_v<T, bool>) {
      return (lo_ | hi_) != 0;
    } else {
      return static_cast<T>(lo_);
    }
  }

  friend constexpr Uint128Portable operator+(Uint128Portable a, Uint128Portable b) {
    const uint64_t lo = a.lo_ + b.lo_;
    return FromWords(a.hi_ + b.hi_ + (lo < a.lo_ ? 1 : 0), lo);
  }
  friend constexpr Uint128Portable operator-(Uint128Portable a, Uint128Portable b) {
    return FromWords(a.hi_ - b.hi_ - (a.lo_ < b.lo_ ? 1 : 0), a.lo_ - b.lo_);
  }
  friend constexpr Uint128Portable operator*(Uint128Portable a, Uint128Portable b) {
    uint64_t hi = 0, lo = 0;
    int128_internal::Mul64x64(a.lo_, b.lo_, &hi, &lo);
    return FromWords(hi + a.lo_ * b.hi_ + a.hi_ * b.lo_, lo);
  }
  friend constexpr Uint128Portable operator/(Uint128Portable a, Uint128Portable b) {
    Uint128Portable q, r;
    DivMod(a, b, &q, &r);
    return q;
  }
  friend constexpr Uint128Portable operator%(Uint128Portable a, Uint128Portable b) {
    Uint128Portable q, r;
    DivMod(a, b, &q, &r);
    return r;
  }
  friend constexpr Uint128Portable operator&(Uint128Portable a, Uint128Portable b) {
    return FromWords(a.hi_ & b.hi_, a.lo_ & b.lo_);
  }
  friend constexpr Uint128Portable operator|(Uint128Portable a, Uint128Portable b) {
    return FromWords(a.hi_ | b.hi_, a.lo_ | b.lo_);
  }
  friend constexpr Uint128Portable operator^(Uint128Portable a, Uint128Portable b) {
    return FromWords(a.hi_ ^ b.hi_, a.lo_ ^ b.lo_);
  }
  template <typename S, std::enable_if_t<int128_internal::kIsBuiltinInt<S>, int> = 0>
  friend constexpr Uint128Portable operator<<(Uint128Portable a, S count) {
    const auto n = static_cast<unsigned>(count);
    if (n == 0) return a;
    if (n >= 128) return Uint128Portable();
    if (n >= 64) return FromWords(a.lo_ << (n - 64), 0);
    return FromWords((a.hi_ << n) | (a.lo_ >> (64 - n)), a.lo_ << n);
  }
  template <typename S, std::enable_if_t<int128_internal::kIsBuiltinInt<S>, int> = 0>
  friend constexpr Uint128Portable operator>>(Uint128Portable a, S count) {
    const auto n = static_cast<unsigned>(count);
    if (n == 0) return a;
    if (n >= 128) return Uint128Portable();
    if (n >= 64) return FromWords(0, a.hi_ >> (n - 64));
    return FromWords(a.hi_ >> n, (a.lo_ >> n) | (a.hi_ << (64 - n)));
  }
  constexpr Uint128Portable operator~() const { return FromWords(~hi_, ~lo_); }
  constexpr Uint128Portable operator-() const { return Uint128Portable() - *this; }
  constexpr Uint128Portable operator+() const { return *this; }

  friend constexpr bool operator==(Uint128Portable a, Uint128Portable b) {
    return a.hi_ == b.hi_ && a.lo_ == b.lo_;
  }
  friend constexpr bool operator!=(Uint128Portable a, Uint128Portable b) { return !(a == b); }
  friend constexpr bool operator<(Uint128Portable a, Uint128Portable b) {
    return a.hi_ != b.hi_ ? a.hi_ < b.hi_ : a.lo_ < b.lo_;
  }
  friend constexpr bool operator>(Uint128Portable a, Uint128Portable b) { return b < a; }
  friend constexpr bool operator<=(Uint128Portable a, Uint128Portable b) { return !(b < a); }
  friend constexpr bool operator>=(Uint128Portable a, Uint128Portable b) { return !(a < b); }

  constexpr Uint128Portable& operator+=(Uint128Portable b) { return *this = *this + b; }
  constexpr Uint128Portable& operator-=(Uint128Portable b) { return *this = *this - b; }
  constexpr Uint128Portable& operator*=(Uint128Portable b) { return *this = *this * b; }
  constexpr Uint128Portable& operator/=(Uint128Portable b) { return *this = *this / b; }
  constexpr Uint128Portable& operator%=(Uint128Portable b) { return *this = *this % b; }
  constexpr Uint128Portable& operator&=(Uint128Portable b) { return *this = *this & b; }
  constexpr Uint128Portable& operator|=(Uint128Portable b) { return *this = *this | b; }
  constexpr Uint128Portable& operator^=(Uint128Portable b) { return *this = *this ^ b; }
  template <typename S, std::enable_if_t<int128_internal::kIsBuiltinInt<S>, int> = 0>
  constexpr Uint128Portable& operator<<=(S n) {
    return *this = *this << n;
  }
  template <typename S, std::enable_if_t<int128_internal::kIsBuiltinInt<S>, int> = 0>
  constexpr Uint128Portable& operator>>=(S n) {
    return *this = *this >> n;
  }
  constexpr Uint128Portable& operator++() { return *this += 1; }
  constexpr Uint128Portable& operator--() { return *this -= 1; }
  constexpr Uint128Portable operator++(int) {
    const Uint128Portable old = *this;
    *this += 1;
    return old;
  }
  constexpr Uint128Portable operator--(int) {
    const Uint128Portable old = *this;
    *this -= 1;
    return old;
  }

  // Number of leading zero bits (128 for 0).
  constexpr int CountLeadingZeros() const {
    return hi_ != 0 ? std::countl_zero(hi_) : 64 + std::countl_zero(lo_);
  }

  // q = a / b, r = a % b; b must be nonzero.
  static constexpr void DivMod(Uint128Portable a, Uint128Portable b, Uint128Portable* q,
                               Uint128Portable* r) {
    assert(b != Uint128Portable() && "u128 division by zero");
    if (a.hi_ == 0 && b.hi_ == 0) {
      *q = FromWords(0, a.lo_ / b.lo_);
      *r = FromWords(0, a.lo_ % b.lo_);
      return;
    }
    if (a < b) {
      *q = Uint128Portable();
      *r = a;
      return;
    }
    if (b.hi_ == 0 && b.lo_ <= 0xffffffffULL) {  // short division by 32-bit digits
      const uint64_t d = b.lo_;
      const uint64_t digits[4] = {a.hi_ >> 32, a.hi_ & 0xffffffffULL, a.lo_ >> 32,
                                  a.lo_ & 0xffffffffULL};
      uint64_t qd[4] = {0, 0, 0, 0};
      uint64_t rem = 0;
      for (int i = 0; i < 4; ++i) {
        const uint64_t cur = (rem << 32) | digits[i];
        qd[i] = cur / d;
        rem = cur % d;
      }
      *q = FromWords((qd[0] << 32) | qd[1], (qd[2] << 32) | qd[3]);
      *r = FromWords(0, rem);
      return;
    }
    // Shift and subtract, one quotient bit per step (at most 128 steps).
    const int shift = b.CountLeadingZeros() - a.CountLeadingZeros();
    Uint128Portable divisor = b << shift;
    Uint128Portable quotient;
    for (int i = shift; i >= 0; --i) {
      if (a >= divisor) {
        a -= divisor;
        quotient |= Uint128Portable(1) << i;
      }
      divisor >>= 1;
    }
    *q = quotient;
    *r = a;
  }

 private:
  uint64_t lo_ = 0;
  uint64_t hi_ = 0;
};

// Signed 128-bit integer (two's complement) as two 64-bit words.
class Int128Portable {
 public:
  constexpr Int128Portable() = default;
  template <typename T, std::enable_if_t<int128_internal::kIsBuiltinInt<T>, int> = 0>
  constexpr Int128Portable(T x) : u_(x) {}  // NOLINT(runtime/explicit)
  // The same bits: values >= 2^127 become negative, as with the native types.
  explicit constexpr Int128Portable(Uint128Portable x) : u_(x) {}

  static constexpr Int128Portable FromWords(uint64_t hi, uint64_t lo) {
    return Int128Portable(Uint128Portable::FromWords(hi, lo));
  }
  constexpr uint64_t hi() const { return u_.hi(); }
  constexpr uint64_t lo() const { return u_.lo(); }
  constexpr Uint128Portable bits() const { return u_; }
  constexpr bool negative() const { return (u_.hi() >> 63) != 0; }

  template <typename T, std::enable_if_t<int128_internal::kIsBuiltinInt<T>, int> = 0>
  explicit constexpr operator T() const {
    return static_cast<T>(u_);
  }

  friend constexpr Int128Portable operator+(Int128Portable a, Int128Portable b) {
    return Int128Portable(a.u_ + b.u_);
  }
  friend constexpr Int128Portable operator-(Int128Portable a, Int128Portable b) {
    return Int128Portable(a.u_ - b.u_);
  }
  friend constexpr Int128Portable operator*(Int128Portable a, Int128Portable b) {
    return Int128Portable(a.u_ * b.u_);
  }
  // Truncates towards zero; the remainder has the sign of the dividend.
  friend constexpr Int128Portable operator/(Int128Portable a, Int128Portable b) {
    const Int128Portable q(a.Magnitude() / b.Magnitude());
    return a.negative() != b.negative() ? -q : q;
  }
  friend constexpr Int128Portable operator%(Int128Portable a, Int128Portable b) {
    const Int128Portable r(a.Magnitude() % b.Magnitude());
    return a.negative() ? -r : r;
  }
  friend constexpr Int128Portable operator&(Int128Portable a, Int128Portable b) {
    return Int128Portable(a.u_ & b.u_);
  }
  friend constexpr Int128Portable operator|(Int128Portable a, Int128Portable b) {
    return Int128Portable(a.u_ | b.u_);
  }
  friend constexpr Int128Portable operator^(Int128Portable a, Int128Portable b) {
    return Int128Portable(a.u_ ^ b.u_);
  }
  template <typename S, std::enable_if_t<int128_internal::kIsBuiltinInt<S>, int> = 0>
  friend constexpr Int128Portable operator<<(Int128Portable a, S count) {
    return Int128Portable(a.u_ << count);
  }
  // Arithmetic: negative values shift in ones.
  template <typename S, std::enable_if_t<int128_internal::kIsBuiltinInt<S>, int> = 0>
  friend constexpr Int128Portable operator>>(Int128Portable a, S count) {
    const auto n = static_cast<unsigned>(count);
    if (!a.negative()) return Int128Portable(a.u_ >> n);
    return ~Int128Portable(~a.u_ >> n);  // floor division by 2^n
  }
  constexpr Int128Portable operator~() const { return Int128Portable(~u_); }
  constexpr Int128Portable operator-() const { return Int128Portable(-u_); }
  constexpr Int128Portable operator+() const { return *this; }

  friend constexpr bool operator==(Int128Portable a, Int128Portable b) { return a.u_ == b.u_; }
  friend constexpr bool operator!=(Int128Portable a, Int128Portable b) { return a.u_ != b.u_; }
  friend constexpr bool operator<(Int128Portable a, Int128Portable b) {
    // Flipping the sign bit maps the signed order onto the unsigned one.
    constexpr Uint128Portable kSign = Uint128Portable::FromWords(uint64_t{1} << 63, 0);
    return (a.u_ ^ kSign) < (b.u_ ^ kSign);
  }
  friend constexpr bool operator>(Int128Portable a, Int128Portable b) { return b < a; }
  friend constexpr bool operator<=(Int128Portable a, Int128Portable b) { return !(b < a); }
  friend constexpr bool operator>=(Int128Portable a, Int128Portable b) { return !(a < b); }

  constexpr Int128Portable& operator+=(Int128Portable b) { return *this = *this + b; }
  constexpr Int128Portable& operator-=(Int128Portable b) { return *this = *this - b; }
  constexpr Int128Portable& operator*=(Int128Portable b) { return *this = *this * b; }
  constexpr Int128Portable& operator/=(Int128Portable b) { return *this = *this / b; }
  constexpr Int128Portable& operator%=(Int128Portable b) { return *this = *this % b; }
  constexpr Int128Portable& operator&=(Int128Portable b) { return *this = *this & b; }
  constexpr Int128Portable& operator|=(Int128Portable b) { return *this = *this | b; }
  constexpr Int128Portable& operator^=(Int128Portable b) { return *this = *this ^ b; }
  template <typename S, std::enable_if_t<int128_internal::kIsBuiltinInt<S>, int> = 0>
  constexpr Int128Portable& operator<<=(S n) {
    return *this = *this << n;
  }
  template <typename S, std::enable_if_t<int128_internal::kIsBuiltinInt<S>, int> = 0>
  constexpr Int128Portable& operator>>=(S n) {
    return *this = *this >> n;
  }
  constexpr Int128Portable& operator++() { return *this += 1; }
  constexpr Int128Portable& operator--() { return *this -= 1; }
  constexpr Int128Portable operator++(int) {
    const Int128Portable old = *this;
    *this += 1;
    return old;
  }
  constexpr Int128Portable operator--(int) {
    const Int128Portable old = *this;
    *this -= 1;
    return old;
  }

 private:
  // |x| as an unsigned value (2^127 for the minimum).
  constexpr Uint128Portable Magnitude() const { return negative() ? -u_ : u_; }

  Uint128Portable u_;
};

constexpr Uint128Portable::Uint128Portable(const Int128Portable& x)
    : lo_(x.lo()), hi_(x.hi()) {}

#if defined(__SIZEOF_INT128__) && !defined(PRIVAUCTION_PORTABLE_INT128)
#define PRIVAUCTION_NATIVE_INT128 1
__extension__ typedef unsigned __int128 u128;
__extension__ typedef __int128 i128;
#else
#define PRIVAUCTION_NATIVE_INT128 0
using u128 = Uint128Portable;
using i128 = Int128Portable;
#endif

// *out = a + b; returns true if the exact sum does not fit an i128 (then *out wraps mod 2^128).
inline bool AddOverflow(i128 a, i128 b, i128* out) {
#if PRIVAUCTION_NATIVE_INT128
  return __builtin_add_overflow(a, b, out);
#else
  *out = a + b;
  return (a < 0) == (b < 0) && (*out < 0) != (a < 0);
#endif
}

// The 16 bytes at b as a little-endian u128, and back: two word loads (the byte-at-a-time
// shifts they replace cost most of the PRF's time, 58 % of a 10-party king auction).
inline u128 LoadLittleEndian128(const uint8_t* b) {
  uint64_t lo, hi;
  std::memcpy(&lo, b, 8);
  std::memcpy(&hi, b + 8, 8);
  if constexpr (std::endian::native == std::endian::big) {
    lo = __builtin_bswap64(lo);
    hi = __builtin_bswap64(hi);
  }
  return (static_cast<u128>(hi) << 64) | static_cast<u128>(lo);
}

inline void StoreLittleEndian128(u128 v, uint8_t* b) {
  uint64_t lo = static_cast<uint64_t>(v), hi = static_cast<uint64_t>(v >> 64);
  if constexpr (std::endian::native == std::endian::big) {
    lo = __builtin_bswap64(lo);
    hi = __builtin_bswap64(hi);
  }
  std::memcpy(b, &lo, 8);
  std::memcpy(b + 8, &hi, 8);
}

}  // namespace privauction
