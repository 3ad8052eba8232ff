// GF(p) against GMP mpz arithmetic: field laws, edge values, every multiplication path, the
// embeddings, serialisation and the construction / parameter checks.

#include "privauction/field.h"

#include <gmp.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace privauction {
namespace {

constexpr u128 kOne = 1;
constexpr u128 kP127 = (kOne << 127) - 1;
constexpr u128 kAllOnes = ~static_cast<u128>(0);

class Mpz {
 public:
  Mpz() { mpz_init(z_); }
  explicit Mpz(u128 x) : Mpz() { Set(x); }
  ~Mpz() { mpz_clear(z_); }
  Mpz(const Mpz&) = delete;
  Mpz& operator=(const Mpz&) = delete;
  mpz_ptr get() { return z_; }
  // Through 64-bit words, whatever GMP's limb size (64 bits on amd64 and arm64, 32 on armhf).
  void Set(u128 x) {
    const uint64_t words[2] = {static_cast<uint64_t>(x), static_cast<uint64_t>(x >> 64)};
    mpz_import(z_, 2, -1, sizeof(uint64_t), 0, 0, words);
  }
  u128 Get() const {
    EXPECT_GE(mpz_sgn(z_), 0);
    EXPECT_LE(mpz_sizeinbase(z_, 2), 128u);
    uint64_t words[2] = {0, 0};
    size_t count = 0;
    mpz_export(words, &count, -1, sizeof(uint64_t), 0, 0, z_);
    return (static_cast<u128>(words[1]) << 64) | words[0];
  }

 private:
  mpz_t z_;
};

std::string Dec(u128 x) {
  Mpz z(x);
  char* s = mpz_get_str(nullptr, 10, z.get());
  std::string out(s);
  void (*freefunc)(void*, size_t);
  mp_get_memory_functions(nullptr, nullptr, &freefunc);
  freefunc(s, std::strlen(s) + 1);
  return out;
}

// Reference operations via mpz.
u128 RefMul(u128 a, u128 b, u128 p) {
  Mpz x(a), y(b), m(p);
  mpz_mul(x.get(), x.get(), y.get());
  mpz_mod(x.get(), x.get(), m.get());
  return x.Get();
}
u128 RefAdd(u128 a, u128 b, u128 p) {
  Mpz x(a), y(b), m(p);
  mpz_add(x.get(), x.get(), y.get());
  mpz_mod(x.get(), x.get(), m.get());
  return x.Get();
}
u128 RefSub(u128 a, u128 b, u128 p) {
  Mpz x(a), y(b), m(p);
  mpz_sub(x.get(), x.get(), y.get());
  mpz_mod(x.get(), x.get(), m.get());
  return x.Get();
}
u128 RefPow(u128 a, u128 e, u128 p) {
  Mpz x(a), y(e), m(p);
  mpz_powm(x.get(), x.get(), y.get(), m.get());
  return x.Get();
}
u128 RefMod(u128 a, u128 p) {
  Mpz x(a), m(p);
  mpz_mod(x.get(), x.get(), m.get());
  return x.Get();
}

u128 Random128(std::mt19937_64& rng) { return (static_cast<u128>(rng()) << 64) | rng(); }

// Edge values (reduced mod p) followed by `n` uniform random values in [0, p).
std::vector<u128> Samples(u128 p, int n, uint64_t seed) {
  std::vector<u128> v = {0, 1, 2, p - 1, p - 2, p / 2, p / 2 + 1, kOne << 64, (kOne << 64) - 1,
                         kOne << 126, (kOne << 126) - 1, (kOne << 63), kP127 - 1};
  for (u128& x : v) x %= p;
  std::mt19937_64 rng(seed);
  for (int i = 0; i < n; ++i) v.push_back(Random128(rng) % p);
  return v;
}

Field MustField(u128 p) {
  Result<Field> f = Field::FromModulus(p);
  EXPECT_TRUE(f.ok()) << f.status().message();
  return f.ok() ? *f : Field::Mersenne127();
}

// Primes for the generic paths, each with a name for failure messages.
struct NamedPrime {
  const char* name;
  u128 p;
};

u128 NextPrime(u128 from) {
  Mpz z(from);
  mpz_nextprime(z.get(), z.get());
  return z.Get();
}

std::vector<NamedPrime> GenericPrimes() {
  return {
      {"101", 101},
      {"3", 3},
      {"2^61-1", (kOne << 61) - 1},
      {"2^64-59", (kOne << 64) - 59},          // largest one-limb prime
      {"nextprime(2^64)", NextPrime(kOne << 64)},  // smallest two-limb prime
      {"2^89-1", (kOne << 89) - 1},
      {"2^107-1", (kOne << 107) - 1},
      {"nextprime(2^126)", NextPrime(kOne << 126)},
  };
}

TEST(FieldTest, DefaultFieldShape) {
  const Field f = Field::Mersenne127();
  EXPECT_EQ(f.modulus(), kP127);
  EXPECT_TRUE(f.is_mersenne127());
  EXPECT_EQ(f.bits(), 127);
  EXPECT_EQ(f.byte_width(), 16u);
  EXPECT_EQ(f.ToDecimal(), "170141183460469231731687303715884105727");
  EXPECT_EQ(f.Zero().v, 0u);
  EXPECT_EQ(f.One().v, 1u);
}

TEST(FieldTest, ShapeOfOtherPrimes) {
  Field f101 = MustField(101);
  EXPECT_FALSE(f101.is_mersenne127());
  EXPECT_EQ(f101.bits(), 7);
  EXPECT_EQ(f101.byte_width(), 1u);
  EXPECT_EQ(f101.ToDecimal(), "101");
  Field f61 = MustField((kOne << 61) - 1);
  EXPECT_EQ(f61.bits(), 61);
  EXPECT_EQ(f61.byte_width(), 8u);
  Field f64 = MustField((kOne << 64) - 59);
  EXPECT_EQ(f64.bits(), 64);
  EXPECT_EQ(f64.byte_width(), 8u);
  Field f65 = MustField(NextPrime(kOne << 64));
  EXPECT_EQ(f65.bits(), 65);
  EXPECT_EQ(f65.byte_width(), 9u);
  Field f107 = MustField((kOne << 107) - 1);
  EXPECT_FALSE(f107.is_mersenne127());
  EXPECT_EQ(f107.bits(), 107);
  EXPECT_EQ(f107.byte_width(), 14u);
  EXPECT_EQ(f107.ToDecimal(), Dec((kOne << 107) - 1));
  Field m = MustField(kP127);
  EXPECT_TRUE(m.is_mersenne127());
}

TEST(FieldTest, AddSubNegAgainstGmp) {
  std::vector<NamedPrime> primes = GenericPrimes();
  primes.push_back({"2^127-1", kP127});
  for (const NamedPrime& np : primes) {
    SCOPED_TRACE(np.name);
    const Field f = MustField(np.p);
    const std::vector<u128> s = Samples(np.p, 80, 11);
    for (u128 a : s) {
      EXPECT_EQ(f.Neg(Fp{a}).v, RefSub(0, a, np.p));
      EXPECT_EQ(f.Add(Fp{a}, f.Neg(Fp{a})).v, 0u);
      for (u128 b : s) {
        ASSERT_EQ(f.Add(Fp{a}, Fp{b}).v, RefAdd(a, b, np.p));
        ASSERT_EQ(f.Sub(Fp{a}, Fp{b}).v, RefSub(a, b, np.p));
      }
    }
  }
}

TEST(FieldTest, MulMersenneNativeAndGmpAgainstGmp) {
  const Field f = Field::Mersenne127();
  const std::vector<u128> s = Samples(kP127, 150, 12);
  for (u128 a : s) {
    for (u128 b : s) {
      const u128 want = RefMul(a, b, kP127);
      ASSERT_EQ(Field::MulMersenne127(Fp{a}, Fp{b}).v, want);
      ASSERT_EQ(Field::MulMersenne127Gmp(Fp{a}, Fp{b}).v, want);
      ASSERT_EQ(f.Mul(Fp{a}, Fp{b}).v, want);
    }
  }
  EXPECT_EQ(f.Square(Fp{kP127 - 1}).v, 1u);
}

TEST(FieldTest, ReduceMersenne256Extremes) {
  // The largest inputs allowed: high < 2^127, any low.
  const u128 highs[] = {0, 1, kP127 - 1, kP127, (kOne << 126)};
  const u128 lows[] = {0, 1, kP127, kOne << 127, kAllOnes, kAllOnes - 1};
  for (u128 h : highs) {
    for (u128 l : lows) {
      Mpz x(h), y(l), m(kP127);
      mpz_mul_2exp(x.get(), x.get(), 128);
      mpz_add(x.get(), x.get(), y.get());
      mpz_mod(x.get(), x.get(), m.get());
      EXPECT_EQ(Field::ReduceMersenne256(l, h).v, x.Get());
    }
  }
}

TEST(FieldTest, MulGenericAgainstGmp) {
  for (const NamedPrime& np : GenericPrimes()) {
    SCOPED_TRACE(np.name);
    const Field f = MustField(np.p);
    EXPECT_FALSE(f.is_mersenne127());
    const std::vector<u128> s = Samples(np.p, 80, 13);
    for (u128 a : s) {
      for (u128 b : s) ASSERT_EQ(f.Mul(Fp{a}, Fp{b}).v, RefMul(a, b, np.p));
    }
  }
}

TEST(FieldTest, FieldLaws) {
  std::vector<NamedPrime> primes = GenericPrimes();
  primes.push_back({"2^127-1", kP127});
  std::mt19937_64 rng(14);
  for (const NamedPrime& np : primes) {
    SCOPED_TRACE(np.name);
    const Field f = MustField(np.p);
    for (int i = 0; i < 300; ++i) {
      const Fp a{Random128(rng) % np.p}, b{Random128(rng) % np.p}, c{Random128(rng) % np.p};
      ASSERT_EQ(f.Add(a, b), f.Add(b, a));
      ASSERT_EQ(f.Mul(a, b), f.Mul(b, a));
      ASSERT_EQ(f.Add(f.Add(a, b), c), f.Add(a, f.Add(b, c)));
      ASSERT_EQ(f.Mul(f.Mul(a, b), c), f.Mul(a, f.Mul(b, c)));
      ASSERT_EQ(f.Mul(a, f.Add(b, c)), f.Add(f.Mul(a, b), f.Mul(a, c)));
      ASSERT_EQ(f.Sub(a, b), f.Add(a, f.Neg(b)));
      ASSERT_EQ(f.Add(a, f.Zero()), a);
      ASSERT_EQ(f.Mul(a, f.One()), a);
      ASSERT_EQ(f.Mul(a, f.Zero()), f.Zero());
      ASSERT_EQ(f.Square(a), f.Mul(a, a));
    }
  }
}

TEST(FieldTest, InverseGivesOne) {
  std::vector<NamedPrime> primes = GenericPrimes();
  primes.push_back({"2^127-1", kP127});
  for (const NamedPrime& np : primes) {
    SCOPED_TRACE(np.name);
    const Field f = MustField(np.p);
    const int n = f.is_mersenne127() ? 400 : 60;
    for (u128 a : Samples(np.p, n, 15)) {
      if (a == 0) continue;
      const Fp inv = f.Inv(Fp{a});
      ASSERT_LT(inv.v, np.p);
      ASSERT_EQ(f.Mul(Fp{a}, inv).v, 1u) << Dec(a);
      ASSERT_EQ(inv.v, RefPow(a, np.p - 2, np.p));
    }
  }
  const Field f = Field::Mersenne127();
  EXPECT_EQ(f.Inv(f.One()), f.One());
  EXPECT_EQ(f.Inv(Fp{kP127 - 1}).v, kP127 - 1);
  EXPECT_EQ(f.Inv(Fp{2}).v, (kP127 + 1) / 2);
}

TEST(FieldTest, PowAgainstMpzPowm) {
  std::vector<NamedPrime> primes = GenericPrimes();
  primes.push_back({"2^127-1", kP127});
  std::mt19937_64 rng(16);
  for (const NamedPrime& np : primes) {
    SCOPED_TRACE(np.name);
    const Field f = MustField(np.p);
    const u128 exps[] = {0, 1, 2, 3, np.p - 1, np.p - 2, np.p, kAllOnes, kOne << 127};
    for (u128 a : Samples(np.p, 20, 17)) {
      for (u128 e : exps) ASSERT_EQ(f.Pow(Fp{a}, e).v, RefPow(a, e, np.p));
      for (int i = 0; i < 5; ++i) {
        const u128 e = Random128(rng) >> (rng() % 128);
        ASSERT_EQ(f.Pow(Fp{a}, e).v, RefPow(a, e, np.p));
      }
    }
    EXPECT_EQ(f.Pow(f.Zero(), 0), f.One());  // 0^0 = 1
    EXPECT_EQ(f.Pow(f.Zero(), 5), f.Zero());
  }
}

TEST(FieldTest, SqrtOfSquaresIsCanonical) {
  // 3 mod 4 primes only: 2^61-1, 2^89-1, 2^107-1, 2^127-1, 3.
  const u128 primes[] = {3, (kOne << 61) - 1, (kOne << 89) - 1, (kOne << 107) - 1, kP127};
  for (u128 p : primes) {
    SCOPED_TRACE(Dec(p));
    const Field f = MustField(p);
    int non_squares = 0;
    for (u128 x : Samples(p, 150, 18)) {
      const Fp a{x};
      const Fp sq = f.Square(a);
      Result<Fp> r = f.Sqrt(sq);
      ASSERT_TRUE(r.ok()) << r.status().message();
      ASSERT_EQ(f.Square(*r), sq);
      ASSERT_TRUE(r->v == 0 || r->v < p - r->v);  // the smaller root
      ASSERT_TRUE(*r == a || *r == f.Neg(a));
      // -a^2 is a non-square for p = 3 mod 4 (-1 is a non-residue), unless a = 0.
      if (x != 0) {
        Result<Fp> bad = f.Sqrt(f.Neg(sq));
        ASSERT_FALSE(bad.ok());
        ASSERT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
        ASSERT_EQ(bad.status().message(), "not a square");
        ++non_squares;
      }
      // Agreement with the Legendre symbol for a random value.
      Mpz z(x), m(p);
      Result<Fp> rx = f.Sqrt(a);
      ASSERT_EQ(rx.ok(), mpz_legendre(z.get(), m.get()) >= 0);
    }
    EXPECT_GT(non_squares, 0);
  }
}

TEST(FieldTest, SqrtNeedsThreeModFour) {
  const Field f = MustField(101);  // 101 = 1 mod 4
  Result<Fp> r = f.Sqrt(Fp{4});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
}

TEST(FieldTest, IntegerEmbeddingsAndCentredLift) {
  std::vector<NamedPrime> primes = GenericPrimes();
  primes.push_back({"2^127-1", kP127});
  for (const NamedPrime& np : primes) {
    SCOPED_TRACE(np.name);
    const Field f = MustField(np.p);
    const u128 p = np.p;
    const i128 half = static_cast<i128>(p / 2);  // (p-1)/2
    EXPECT_EQ(f.FromInt(0), f.Zero());
    EXPECT_EQ(f.FromInt(-1).v, p - 1);
    EXPECT_EQ(f.ToSigned(Fp{p - 1}), -1);
    EXPECT_EQ(f.ToSigned(Fp{p / 2}), half);
    EXPECT_EQ(f.ToSigned(Fp{p / 2 + 1}), -half);
    // Round trips of everything representable in the centred range.
    std::mt19937_64 rng(19);
    for (int i = 0; i < 300; ++i) {
      i128 x = static_cast<i128>(Random128(rng) % (p / 2 + 1));
      if (i & 1) x = -x;
      ASSERT_EQ(f.ToSigned(f.FromI128(x)), x);
      ASSERT_EQ(f.FromI128(x).v, RefSub(x >= 0 ? static_cast<u128>(x) : 0,
                                        x >= 0 ? 0 : static_cast<u128>(-x), p));
    }
    EXPECT_EQ(f.ToSigned(f.FromI128(half)), half);
    EXPECT_EQ(f.ToSigned(f.FromI128(-half)), -half);
    for (u128 a : Samples(p, 100, 20)) {
      const i128 s = f.ToSigned(Fp{a});
      ASSERT_GT(s, -static_cast<i128>(p / 2) - 1);
      ASSERT_LE(s, half);
      ASSERT_EQ(f.FromI128(s).v, a);
    }
    // Extremes reduce correctly (also when |x| >= p for small p).
    const int64_t i64s[] = {INT64_MIN, INT64_MIN + 1, INT64_MAX, -2, 2, -101, 101};
    for (int64_t x : i64s) {
      const u128 mag = x < 0 ? static_cast<u128>(-(static_cast<i128>(x))) : static_cast<u128>(x);
      const u128 want = x < 0 ? RefSub(0, mag % p, p) : mag % p;
      ASSERT_EQ(f.FromInt(x).v, want) << static_cast<long long>(x);
    }
    const i128 i128_min = static_cast<i128>(kOne << 127);
    const i128 i128_max = static_cast<i128>((kOne << 127) - 1);
    EXPECT_EQ(f.FromI128(i128_min).v, RefSub(0, RefMod(kOne << 127, p), p));
    EXPECT_EQ(f.FromI128(i128_max).v, RefMod((kOne << 127) - 1, p));
    const u128 u128s[] = {0, p - 1, p, p + 1, kOne << 127, kAllOnes, kAllOnes - 1};
    for (u128 x : u128s) ASSERT_EQ(f.FromU128(x).v, RefMod(x, p));
  }
  // The default field holds every int64 without wrapping.
  const Field f = Field::Mersenne127();
  EXPECT_EQ(f.ToSigned(f.FromInt(INT64_MIN)), static_cast<i128>(INT64_MIN));
  EXPECT_EQ(f.ToSigned(f.FromInt(INT64_MAX)), static_cast<i128>(INT64_MAX));
  EXPECT_EQ(f.FromInt(-5).v, kP127 - 5);
}

TEST(FieldTest, PowerOfTwo) {
  std::vector<NamedPrime> primes = GenericPrimes();
  primes.push_back({"2^127-1", kP127});
  for (const NamedPrime& np : primes) {
    SCOPED_TRACE(np.name);
    const Field f = MustField(np.p);
    for (int k = 0; k < 256; ++k) ASSERT_EQ(f.PowerOfTwo(k).v, RefPow(2, k, np.p)) << k;
  }
  const Field f = Field::Mersenne127();
  EXPECT_EQ(f.PowerOfTwo(127), f.One());
  EXPECT_EQ(f.PowerOfTwo(126).v, kOne << 126);
}

TEST(FieldTest, FromUniform256AgainstMpzMod) {
  std::vector<NamedPrime> primes = GenericPrimes();
  primes.push_back({"2^127-1", kP127});
  for (const NamedPrime& np : primes) {
    SCOPED_TRACE(np.name);
    const Field f = MustField(np.p);
    Mpz m(np.p);
    std::mt19937_64 rng(21);
    std::vector<std::vector<uint8_t>> inputs;
    inputs.emplace_back(32, 0x00);
    inputs.emplace_back(32, 0xff);
    std::vector<uint8_t> top(32, 0xff);
    top[31] = 0x7f;  // 2^255 - 1
    inputs.push_back(top);
    std::vector<uint8_t> pbytes(32, 0);  // exactly p
    for (int i = 0; i < 16; ++i) pbytes[i] = static_cast<uint8_t>(np.p >> (8 * i));
    inputs.push_back(pbytes);
    for (int i = 0; i < 500; ++i) {
      std::vector<uint8_t> b(32);
      for (uint8_t& c : b) c = static_cast<uint8_t>(rng());
      inputs.push_back(b);
    }
    for (const auto& b : inputs) {
      Mpz x;
      mpz_import(x.get(), 32, -1, 1, 0, 0, b.data());  // little-endian bytes
      mpz_mod(x.get(), x.get(), m.get());
      ASSERT_EQ(f.FromUniform256(b.data()).v, x.Get());
    }
  }
}

TEST(FieldTest, SerializeRoundTripAndRejection) {
  std::vector<NamedPrime> primes = GenericPrimes();
  primes.push_back({"2^127-1", kP127});
  for (const NamedPrime& np : primes) {
    SCOPED_TRACE(np.name);
    const Field f = MustField(np.p);
    const size_t w = f.byte_width();
    std::vector<uint8_t> buf(w + 1, 0xee);  // a sentinel after the element
    for (u128 a : Samples(np.p, 200, 22)) {
      f.Serialize(Fp{a}, buf.data());
      ASSERT_EQ(buf[w], 0xee);  // writes exactly byte_width() bytes
      u128 back = 0;
      for (size_t i = w; i-- > 0;) back = (back << 8) | buf[i];
      ASSERT_EQ(back, a);  // little-endian
      Result<Fp> r = f.Deserialize(buf.data());
      ASSERT_TRUE(r.ok());
      ASSERT_EQ(r->v, a);
    }
    // p itself and the all-ones pattern of byte_width() bytes are out of range.
    std::vector<uint8_t> pb(w);
    for (size_t i = 0; i < w; ++i) pb[i] = static_cast<uint8_t>(np.p >> (8 * i));
    Result<Fp> r = f.Deserialize(pb.data());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
    EXPECT_EQ(r.status().message(), "field element out of range");
    std::vector<uint8_t> ones(w, 0xff);
    r = f.Deserialize(ones.data());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  }
  // 2^128 - 1 in the default 16-byte encoding.
  const Field f = Field::Mersenne127();
  uint8_t ones[16];
  std::memset(ones, 0xff, sizeof ones);
  Result<Fp> r = f.Deserialize(ones);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_EQ(r.status().message(), "field element out of range");
  uint8_t pm1[16];
  std::memset(pm1, 0xff, sizeof pm1);
  pm1[0] = 0xfe;
  pm1[15] = 0x7f;
  r = f.Deserialize(pm1);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->v, kP127 - 1);
}

void ExpectInvalid(const std::string& s, const std::string& message_part) {
  Result<Field> f = Field::FromString(s);
  ASSERT_FALSE(f.ok()) << s;
  EXPECT_EQ(f.status().code(), StatusCode::kInvalidArgument) << s;
  EXPECT_NE(f.status().message().find(message_part), std::string::npos)
      << s << ": " << f.status().message();
}

TEST(FieldTest, FromStringAcceptsDecimalAndHex) {
  Result<Field> d = Field::FromString("170141183460469231731687303715884105727");
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_TRUE(d->is_mersenne127());
  Result<Field> h = Field::FromString("0x7fffffffffffffffffffffffffffffff");
  ASSERT_TRUE(h.ok()) << h.status().message();
  EXPECT_TRUE(h->is_mersenne127());
  EXPECT_EQ(h->modulus(), kP127);
  Result<Field> H = Field::FromString("0X7FFFFFFFFFFFFFFFFFFFFFFFFFFFFFFF");
  ASSERT_TRUE(H.ok());
  EXPECT_EQ(H->modulus(), kP127);
  Result<Field> small = Field::FromString("101");
  ASSERT_TRUE(small.ok());
  EXPECT_EQ(small->modulus(), 101u);
  EXPECT_FALSE(small->is_mersenne127());
  Result<Field> three = Field::FromString("3");
  ASSERT_TRUE(three.ok());
  Result<Field> p107 = Field::FromString(Dec((kOne << 107) - 1));
  ASSERT_TRUE(p107.ok());
  EXPECT_EQ(p107->modulus(), (kOne << 107) - 1);
  EXPECT_FALSE(p107->is_mersenne127());
}

TEST(FieldTest, FromStringRejects) {
  ExpectInvalid("abc", "not a decimal or 0x-hex number");
  ExpectInvalid("", "not a decimal or 0x-hex number");
  ExpectInvalid("0x", "not a decimal or 0x-hex number");
  ExpectInvalid("-7", "not a decimal or 0x-hex number");
  ExpectInvalid("1 01", "not a decimal or 0x-hex number");
  ExpectInvalid(" 101", "not a decimal or 0x-hex number");
  ExpectInvalid("0x1g", "not a decimal or 0x-hex number");
  ExpectInvalid("12a", "not a decimal or 0x-hex number");
  ExpectInvalid("0", "at least 3");
  ExpectInvalid("1", "at least 3");
  ExpectInvalid("2", "at least 3");
  ExpectInvalid("4", "not prime");
  ExpectInvalid("100", "not prime");
  ExpectInvalid(Dec((kOne << 61) + 1), "not prime");  // 2^61 + 1 = 3 * ...
  ExpectInvalid(Dec(kOne << 127), "below 2^127");
  ExpectInvalid("170141183460469231731687303715884105729", "below 2^127");  // 2^127 + 1
  ExpectInvalid("0x80000000000000000000000000000001", "below 2^127");
  ExpectInvalid("999999999999999999999999999999999999999999999999999", "below 2^127");
  ExpectInvalid(Dec(kP127 - 2), "not prime");
}

TEST(FieldTest, FromModulusRejects) {
  EXPECT_EQ(Field::FromModulus(0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Field::FromModulus(2).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Field::FromModulus(kOne << 127).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Field::FromModulus(kAllOnes).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(Field::FromModulus(91).status().code(), StatusCode::kInvalidArgument);  // 7 * 13
  EXPECT_TRUE(Field::FromModulus(kP127).ok());
}

TEST(FieldTest, CheckComparisonParams) {
  const Field f = Field::Mersenne127();
  EXPECT_TRUE(f.CheckComparisonParams(32, 40).ok());
  EXPECT_TRUE(f.CheckComparisonParams(64, 40).ok());
  EXPECT_TRUE(f.CheckComparisonParams(84, 40).ok());  // 2^126 < p
  Status s = f.CheckComparisonParams(85, 40);          // needs p > 2^127
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  s = f.CheckComparisonParams(90, 40);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "field too small for comparisons: need p > 2^(ell+kappa+2) = 2^132 for ell=90, "
            "kappa=40; p has 127 bits");
  EXPECT_EQ(f.CheckComparisonParams(0, 40).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(f.CheckComparisonParams(32, 0).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(f.CheckComparisonParams(-1, 40).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(f.CheckComparisonParams(2147483647, 2147483647).code(),
            StatusCode::kInvalidArgument);

  // 2^107 - 1 > 2^(64+40+2) = 2^106, but not > 2^107.
  const Field f107 = MustField((kOne << 107) - 1);
  EXPECT_TRUE(f107.CheckComparisonParams(64, 40).ok());
  s = f107.CheckComparisonParams(65, 40);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "field too small for comparisons: need p > 2^(ell+kappa+2) = 2^107 for ell=65, "
            "kappa=40; p has 107 bits");

  // A large prime p = 1 mod 4 is rejected even though it is big enough.
  u128 q = kOne << 120;
  do q = NextPrime(q); while (q % 4 != 1);
  const Field f1 = MustField(q);
  s = f1.CheckComparisonParams(32, 40);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("3 mod 4"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace privauction
