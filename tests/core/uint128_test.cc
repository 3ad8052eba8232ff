// The portable 128-bit classes (Uint128Portable, Int128Portable) against the native __int128 of
// this compiler, for every operator on edge values and seeded random values; known answers that
// need no __int128 (so they also run on armhf); and which type u128 is in this build.

#include "privauction/uint128.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

namespace privauction {
namespace {

using U = Uint128Portable;
using I = Int128Portable;

static_assert(std::is_same_v<u128, U> == (PRIVAUCTION_NATIVE_INT128 == 0));
static_assert(std::is_same_v<i128, I> == (PRIVAUCTION_NATIVE_INT128 == 0));
#if defined(PRIVAUCTION_PORTABLE_INT128) || !defined(__SIZEOF_INT128__)
static_assert(PRIVAUCTION_NATIVE_INT128 == 0, "the portable option must select the classes");
#endif

// Compile-time use, as the field's constants need it.
constexpr U kOne = 1;
constexpr U kP127 = (kOne << 127) - 1;
static_assert(kP127.hi() == 0x7fffffffffffffffULL && kP127.lo() == ~0ULL);
static_assert((kP127 * kP127).lo() == 1 && (kP127 * kP127).hi() == 0);  // 2^254 - 2^128 + 1
static_assert(kP127 / 10 * 10 + kP127 % 10 == kP127 && kP127 % 10 == 7);
static_assert((kP127 / (U(1) << 70)) == (kP127 >> 70));
static_assert(I(-5) / 2 == -2 && I(-5) % 2 == -1 && (I(-5) >> 1) == -3);

std::string Decimal(U x) {
  if (x == 0) return "0";
  std::string s;
  while (x != 0) {
    s.insert(s.begin(), static_cast<char>('0' + static_cast<int>(x % 10)));
    x /= 10;
  }
  return s;
}

TEST(Uint128Portable, KnownAnswers) {
  const U max = ~U(0);
  EXPECT_EQ(Decimal(max), "340282366920938463463374607431768211455");
  EXPECT_EQ(Decimal(kP127), "170141183460469231731687303715884105727");
  EXPECT_EQ(Decimal(U(1) << 64), "18446744073709551616");
  // (2^64 - 1)^2 = 2^128 - 2^65 + 1.
  const U sq = U(~0ULL) * U(~0ULL);
  EXPECT_EQ(sq.hi(), ~0ULL - 1);
  EXPECT_EQ(sq.lo(), 1u);
  EXPECT_EQ(max + 1, U(0));
  EXPECT_EQ(U(0) - 1, max);
  EXPECT_EQ(max / (U(1) << 64), U(~0ULL));
  EXPECT_EQ(max % 10, U(5));
  EXPECT_EQ(kP127 / 3, U::FromWords(0x2aaaaaaaaaaaaaaaULL, 0xaaaaaaaaaaaaaaaaULL));
  EXPECT_EQ(kP127 % 1000000007, U(kP127 - (kP127 / 1000000007) * 1000000007));
  EXPECT_EQ(U(-1), max);  // built-in signed values sign-extend
  EXPECT_EQ(static_cast<uint64_t>(max >> 1), ~0ULL);
  EXPECT_EQ(static_cast<int64_t>(I(INT64_MIN)), INT64_MIN);
  EXPECT_EQ(I(INT64_MIN) * 2, -(I(1) << 64));
  EXPECT_EQ(I(-7) / 2, I(-3));
  EXPECT_EQ(I(-7) % 2, I(-1));
  EXPECT_EQ(I(7) % -2, I(1));
  EXPECT_EQ(I(-1) >> 100, I(-1));
  EXPECT_TRUE(I(-1) < I(0));
  EXPECT_TRUE(I(1) << 127 < I(0));
  EXPECT_EQ(static_cast<U>(I(-1)), max);
  EXPECT_EQ(static_cast<I>(max), I(-1));
}

TEST(Uint128Portable, MixedExpressionsAreUnsignedLikeNative) {
  const I minus_one = -1;
  const U one = 1;
  EXPECT_TRUE(one < minus_one);  // -1 converts to 2^128 - 1, as with the native types
  EXPECT_EQ(minus_one + one, U(0));
  const bool pick = true;
  const U chosen = pick ? one : minus_one;
  EXPECT_EQ(chosen, one);
  std::set<U> s = {U(3), U(1), ~U(0), U(1) << 64};
  EXPECT_EQ(*s.begin(), U(1));
  EXPECT_EQ(*s.rbegin(), ~U(0));
  EXPECT_EQ(std::max<I>(-3, 2), I(2));
  EXPECT_EQ(std::clamp<I>(I(1) << 100, 1, 1000), I(1000));
  EXPECT_FALSE(static_cast<bool>(U(0)));
  EXPECT_TRUE(static_cast<bool>(U(1) << 100));  // bool is "nonzero", not the low word
  EXPECT_TRUE(static_cast<bool>(I(1) << 127));
  EXPECT_EQ(static_cast<uint8_t>(U(0x1ff)), 0xff);
  EXPECT_EQ(static_cast<int>(I(-2)), -2);
  EXPECT_EQ(U(static_cast<unsigned char>(200)), U(200));
  EXPECT_EQ(I(static_cast<int8_t>(-100)), I(-100));
}

TEST(Uint128Portable, AddOverflowOfTheBuildsI128) {
  const i128 max = static_cast<i128>((static_cast<u128>(1) << 127) - 1);
  const i128 min = -max - 1;
  i128 s = 0;
  EXPECT_FALSE(AddOverflow(max - 1, 1, &s));
  EXPECT_TRUE(s == max);
  EXPECT_TRUE(AddOverflow(max, 1, &s));
  EXPECT_TRUE(s == min);
  EXPECT_TRUE(AddOverflow(min, -1, &s));
  EXPECT_FALSE(AddOverflow(min, max, &s));
  EXPECT_TRUE(s == -1);
  EXPECT_FALSE(AddOverflow(-5, 3, &s));
  EXPECT_TRUE(s == -2);
}

#ifdef __SIZEOF_INT128__

__extension__ typedef unsigned __int128 NU;
__extension__ typedef __int128 NI;

NU Native(U x) { return (static_cast<NU>(x.hi()) << 64) | x.lo(); }
NI Native(I x) { return static_cast<NI>(Native(x.bits())); }
U Portable(NU x) { return U::FromWords(static_cast<uint64_t>(x >> 64), static_cast<uint64_t>(x)); }
I PortableSigned(NU x) { return I(Portable(x)); }

#define EXPECT_SAME_U(portable, native) EXPECT_EQ(Native(portable), (native))
#define EXPECT_SAME_I(portable, native) EXPECT_TRUE(Native(portable) == (native))

// Edge values and seeded random values of every bit length (as unsigned bit patterns).
std::vector<NU> Values(int n_random, uint64_t seed) {
  const NU one = 1;
  std::vector<NU> v = {0, 1, 2, 3, 5, 7, 10, 0xffffffffULL, one << 32, (one << 32) + 1,
                       (one << 63) - 1, one << 63, (one << 64) - 1, one << 64, (one << 64) + 1,
                       (one << 64) + 0xffffffffULL, one << 96, (one << 127) - 1, one << 127,
                       (one << 127) + 1, ~static_cast<NU>(0), ~static_cast<NU>(0) - 1,
                       ~static_cast<NU>(0) - 9, static_cast<NU>(-static_cast<NI>(2)),
                       static_cast<NU>(-static_cast<NI>(10)), static_cast<NU>(INT64_MIN),
                       static_cast<NU>(static_cast<NI>(INT64_MIN)), one << 65, (one << 100) + 12345};
  std::mt19937_64 rng(seed);
  for (int i = 0; i < n_random; ++i) {
    const NU x = (static_cast<NU>(rng()) << 64) | rng();
    switch (i % 4) {
      case 0: v.push_back(x); break;
      case 1: v.push_back(x >> (rng() % 128)); break;
      case 2: v.push_back(static_cast<NU>(-static_cast<NI>(x >> (rng() % 128)))); break;
      default: v.push_back(rng() % 1000); break;
    }
  }
  return v;
}

TEST(Uint128Portable, Mul64x64MatchesNative) {
  std::mt19937_64 rng(7);
  const uint64_t edges[] = {0, 1, 0xffffffffULL, 1ULL << 32, 1ULL << 63, ~0ULL, ~0ULL - 1};
  std::vector<uint64_t> v(std::begin(edges), std::end(edges));
  for (int i = 0; i < 2000; ++i) v.push_back(rng() >> (rng() % 64));
  for (uint64_t a : v) {
    for (uint64_t b : edges) {
      uint64_t hi = 0, lo = 0;
      int128_internal::Mul64x64(a, b, &hi, &lo);
      ASSERT_EQ((static_cast<NU>(hi) << 64) | lo, static_cast<NU>(a) * b) << a << " * " << b;
      int128_internal::Mul64x64(b, a, &hi, &lo);
      ASSERT_EQ((static_cast<NU>(hi) << 64) | lo, static_cast<NU>(a) * b);
    }
  }
}

TEST(Uint128Portable, BinaryOperatorsMatchNative) {
  const std::vector<NU> v = Values(220, 1);
  int divisions = 0;
  for (NU a : v) {
    const U pa = Portable(a);
    for (NU b : v) {
      const U pb = Portable(b);
      EXPECT_SAME_U(pa + pb, a + b);
      EXPECT_SAME_U(pa - pb, a - b);
      EXPECT_SAME_U(pa * pb, a * b);
      EXPECT_SAME_U(pa & pb, a & b);
      EXPECT_SAME_U(pa | pb, a | b);
      EXPECT_SAME_U(pa ^ pb, a ^ b);
      if (b != 0) {
        EXPECT_SAME_U(pa / pb, a / b);
        EXPECT_SAME_U(pa % pb, a % b);
        ++divisions;
      }
      EXPECT_EQ(pa == pb, a == b);
      EXPECT_EQ(pa != pb, a != b);
      EXPECT_EQ(pa < pb, a < b);
      EXPECT_EQ(pa > pb, a > b);
      EXPECT_EQ(pa <= pb, a <= b);
      EXPECT_EQ(pa >= pb, a >= b);
      if (::testing::Test::HasFailure()) {
        FAIL() << "first mismatch at a=" << static_cast<uint64_t>(a >> 64) << ":"
               << static_cast<uint64_t>(a) << " b=" << static_cast<uint64_t>(b >> 64) << ":"
               << static_cast<uint64_t>(b);
      }
    }
  }
  EXPECT_GT(divisions, 60000);
}

TEST(Uint128Portable, SignedBinaryOperatorsMatchNative) {
  const std::vector<NU> v = Values(220, 2);
  const NI kMin = static_cast<NI>(static_cast<NU>(1) << 127);
  for (NU ua : v) {
    const NI a = static_cast<NI>(ua);
    const I pa = PortableSigned(ua);
    for (NU ub : v) {
      const NI b = static_cast<NI>(ub);
      const I pb = PortableSigned(ub);
      // Signed overflow is undefined for the native type: compare the wrapped results bitwise.
      EXPECT_SAME_U((pa + pb).bits(), ua + ub);
      EXPECT_SAME_U((pa - pb).bits(), ua - ub);
      EXPECT_SAME_U((pa * pb).bits(), ua * ub);
      EXPECT_SAME_I(pa & pb, a & b);
      EXPECT_SAME_I(pa | pb, a | b);
      EXPECT_SAME_I(pa ^ pb, a ^ b);
      if (b != 0 && !(a == kMin && b == -1)) {
        EXPECT_SAME_I(pa / pb, a / b);
        EXPECT_SAME_I(pa % pb, a % b);
      }
      EXPECT_EQ(pa == pb, a == b);
      EXPECT_EQ(pa != pb, a != b);
      EXPECT_EQ(pa < pb, a < b);
      EXPECT_EQ(pa > pb, a > b);
      EXPECT_EQ(pa <= pb, a <= b);
      EXPECT_EQ(pa >= pb, a >= b);
      if (::testing::Test::HasFailure()) {
        FAIL() << "first mismatch at a=" << static_cast<uint64_t>(ua >> 64) << ":"
               << static_cast<uint64_t>(ua) << " b=" << static_cast<uint64_t>(ub >> 64) << ":"
               << static_cast<uint64_t>(ub);
      }
    }
  }
}

TEST(Uint128Portable, ShiftsMatchNative) {
  for (NU a : Values(200, 3)) {
    const U pa = Portable(a);
    const NI sa = static_cast<NI>(a);
    const I ps = PortableSigned(a);
    for (int n = 0; n < 128; ++n) {
      ASSERT_EQ(Native(pa << n), a << n) << n;
      ASSERT_EQ(Native(pa >> n), a >> n) << n;
      ASSERT_EQ(Native((ps << n).bits()), a << n) << n;  // left shift of a signed value: the bits
      ASSERT_TRUE(Native(ps >> n) == (sa >> n)) << n;    // arithmetic
      ASSERT_EQ(Native(pa << static_cast<uint64_t>(n)), a << n);
      ASSERT_EQ(Native(pa >> static_cast<int64_t>(n)), a >> n);
      U c = pa;
      c <<= n;
      ASSERT_EQ(Native(c), a << n);
      c = pa;
      c >>= n;
      ASSERT_EQ(Native(c), a >> n);
      I d = ps;
      d >>= n;
      ASSERT_TRUE(Native(d) == (sa >> n));
    }
  }
}

TEST(Uint128Portable, UnaryAndIncrementMatchNative) {
  for (NU a : Values(500, 4)) {
    const U pa = Portable(a);
    const NI sa = static_cast<NI>(a);
    const I ps = PortableSigned(a);
    EXPECT_SAME_U(~pa, ~a);
    EXPECT_SAME_U(-pa, -a);
    EXPECT_SAME_U(+pa, a);
    EXPECT_SAME_U((-ps).bits(), static_cast<NU>(0) - a);  // -min wraps to min
    EXPECT_SAME_I(~ps, ~sa);
    U x = pa;
    EXPECT_SAME_U(x++, a);
    EXPECT_SAME_U(x, a + 1);
    EXPECT_SAME_U(++x, a + 2);
    EXPECT_SAME_U(x--, a + 2);
    EXPECT_SAME_U(--x, a);
    I y = ps;
    EXPECT_SAME_U((y++).bits(), a);
    EXPECT_SAME_U((++y).bits(), a + 2);
    EXPECT_SAME_U((y--).bits(), a + 2);
    EXPECT_SAME_U((--y).bits(), a);
    EXPECT_EQ(static_cast<bool>(pa), a != 0);
    EXPECT_EQ(static_cast<bool>(ps), a != 0);
    EXPECT_EQ(!pa, a == 0);
    EXPECT_EQ(pa.CountLeadingZeros(),
              a == 0 ? 128
                     : (a >> 64 != 0 ? __builtin_clzll(static_cast<uint64_t>(a >> 64))
                                     : 64 + __builtin_clzll(static_cast<uint64_t>(a))));
  }
}

TEST(Uint128Portable, CompoundAssignmentMatchesNative) {
  const std::vector<NU> v = Values(60, 5);
  for (NU a : v) {
    for (NU b : v) {
      const U pb = Portable(b);
      U x = Portable(a);
      x += pb;
      EXPECT_SAME_U(x, a + b);
      x = Portable(a);
      x -= pb;
      EXPECT_SAME_U(x, a - b);
      x = Portable(a);
      x *= pb;
      EXPECT_SAME_U(x, a * b);
      x = Portable(a);
      x &= pb;
      EXPECT_SAME_U(x, a & b);
      x = Portable(a);
      x |= pb;
      EXPECT_SAME_U(x, a | b);
      x = Portable(a);
      x ^= pb;
      EXPECT_SAME_U(x, a ^ b);
      I y = PortableSigned(a);
      y += PortableSigned(b);
      EXPECT_SAME_U(y.bits(), a + b);
      y = PortableSigned(a);
      y -= PortableSigned(b);
      EXPECT_SAME_U(y.bits(), a - b);
      y = PortableSigned(a);
      y *= PortableSigned(b);
      EXPECT_SAME_U(y.bits(), a * b);
      if (b != 0) {
        x = Portable(a);
        x /= pb;
        EXPECT_SAME_U(x, a / b);
        x = Portable(a);
        x %= pb;
        EXPECT_SAME_U(x, a % b);
        const NI sa = static_cast<NI>(a), sb = static_cast<NI>(b);
        if (!(sb == -1 && sa == static_cast<NI>(static_cast<NU>(1) << 127))) {
          y = PortableSigned(a);
          y /= PortableSigned(b);
          EXPECT_SAME_I(y, sa / sb);
          y = PortableSigned(a);
          y %= PortableSigned(b);
          EXPECT_SAME_I(y, sa % sb);
        }
      }
    }
  }
}

TEST(Uint128Portable, ConversionsMatchNative) {
  std::mt19937_64 rng(6);
  const int64_t edges[] = {0, 1, -1, 2, -2, INT64_MIN, INT64_MAX, INT32_MIN, INT32_MAX};
  std::vector<int64_t> v(std::begin(edges), std::end(edges));
  for (int i = 0; i < 1000; ++i) v.push_back(static_cast<int64_t>(rng() >> (rng() % 64)));
  for (int64_t s : v) {
    const uint64_t u = static_cast<uint64_t>(s);
    EXPECT_SAME_U(U(s), static_cast<NU>(s));  // sign-extends
    EXPECT_SAME_U(U(u), static_cast<NU>(u));
    EXPECT_SAME_I(I(s), static_cast<NI>(s));
    EXPECT_SAME_I(I(u), static_cast<NI>(u));
    EXPECT_SAME_I(I(static_cast<int>(s)), static_cast<NI>(static_cast<int>(s)));
    EXPECT_SAME_U(U(static_cast<uint32_t>(s)), static_cast<NU>(static_cast<uint32_t>(s)));
    EXPECT_SAME_U(U(static_cast<int16_t>(s)), static_cast<NU>(static_cast<int16_t>(s)));
  }
  for (NU a : Values(1000, 8)) {
    const U pa = Portable(a);
    const I ps = PortableSigned(a);
    EXPECT_EQ(static_cast<uint64_t>(pa), static_cast<uint64_t>(a));
    EXPECT_EQ(static_cast<int64_t>(pa), static_cast<int64_t>(a));
    EXPECT_EQ(static_cast<uint32_t>(pa), static_cast<uint32_t>(a));
    EXPECT_EQ(static_cast<int>(ps), static_cast<int>(static_cast<NI>(a)));
    EXPECT_EQ(static_cast<uint8_t>(pa), static_cast<uint8_t>(a));
    EXPECT_EQ(static_cast<int64_t>(ps), static_cast<int64_t>(static_cast<NI>(a)));
    EXPECT_SAME_U(static_cast<U>(ps), a);
    EXPECT_SAME_I(static_cast<I>(pa), static_cast<NI>(a));
    const U implicit = ps;  // i128 -> u128 is implicit, as natively
    EXPECT_SAME_U(implicit, a);
  }
}

#endif  // __SIZEOF_INT128__

}  // namespace
}  // namespace privauction
