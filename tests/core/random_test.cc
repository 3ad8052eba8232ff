#include "privauction/random.h"

#include <gtest/gtest.h>
#include <openssl/evp.h>
#include <openssl/sha.h>

#include <array>
#include <cstring>
#include <limits>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "privauction/field.h"
#include "privauction/testkit/chi_square.h"

namespace privauction {
namespace {

using testkit::ChiSquareUniform;

// Chi-square critical values at an upper-tail p-value of 1e-6 (computed from the regularised
// incomplete gamma function): a correct generator fails one of these with probability 1e-6, and
// the seeds are fixed, so the tests are deterministic anyway.
constexpr double kChi2Df9 = 44.81;   // df = 9
constexpr double kChi2Df10 = 46.86;  // df = 10

std::vector<uint8_t> Bytes(Prg& prg, size_t n) {
  std::vector<uint8_t> b(n);
  prg.Fill(b.data(), n);
  return b;
}

// Reference AES-128-CTR keystream straight from libcrypto, starting at a 128-bit block index.
std::vector<uint8_t> ReferenceKeystream(const Prg::Seed& key, u128 block, size_t n) {
  uint8_t iv[16];
  for (int i = 15; i >= 0; --i) {
    iv[i] = static_cast<uint8_t>(block);
    block >>= 8;
  }
  std::vector<uint8_t> out(n, 0);
  EVP_CIPHER_CTX* ctx = EVP_CIPHER_CTX_new();
  EXPECT_EQ(EVP_EncryptInit_ex2(ctx, EVP_aes_128_ctr(), key.data(), iv, nullptr), 1);
  int outl = 0;
  EXPECT_EQ(EVP_EncryptUpdate(ctx, out.data(), &outl, out.data(), static_cast<int>(n)), 1);
  EVP_CIPHER_CTX_free(ctx);
  return out;
}

TEST(PrgTest, FromSeedIsDeterministic) {
  Prg a = Prg::FromSeed(42, 1);
  Prg b = Prg::FromSeed(42, 1);
  EXPECT_EQ(Bytes(a, 10000), Bytes(b, 10000));
}

TEST(PrgTest, FromSeedSeparatesSeedsAndLabels) {
  Prg base = Prg::FromSeed(42, 1);
  Prg other_label = Prg::FromSeed(42, 2);
  Prg other_seed = Prg::FromSeed(43, 1);
  Prg swapped = Prg::FromSeed(1, 42);
  const auto x = Bytes(base, 64);
  EXPECT_NE(x, Bytes(other_label, 64));
  EXPECT_NE(x, Bytes(other_seed, 64));
  EXPECT_NE(x, Bytes(swapped, 64));
}

TEST(PrgTest, FromSeedKeyIsSha256OfLittleEndianSeedAndLabel) {
  const uint64_t seed = 0x0123456789abcdefULL, label = 0xfedcba9876543210ULL;
  uint8_t input[16];
  for (int i = 0; i < 8; ++i) {
    input[i] = static_cast<uint8_t>(seed >> (8 * i));
    input[8 + i] = static_cast<uint8_t>(label >> (8 * i));
  }
  uint8_t digest[SHA256_DIGEST_LENGTH];
  ASSERT_EQ(EVP_Digest(input, sizeof(input), digest, nullptr, EVP_sha256(), nullptr), 1);
  Prg::Seed key;
  std::memcpy(key.data(), digest, key.size());
  Prg from_seed = Prg::FromSeed(seed, label);
  Prg from_key = Prg::FromKey(key);
  EXPECT_EQ(Bytes(from_seed, 5000), Bytes(from_key, 5000));
}

TEST(PrgTest, StreamIsAes128CtrFromBlockZero) {
  // Known answer: AES-128 with the all-zero key on the all-zero block.
  const uint8_t kAesZero[16] = {0x66, 0xe9, 0x4b, 0xd4, 0xef, 0x8a, 0x2c, 0x3b,
                                0x88, 0x4c, 0xfa, 0x59, 0xca, 0x34, 0x2b, 0x2e};
  Prg::Seed zero{};
  Prg prg = Prg::FromKey(zero);
  const auto first = Bytes(prg, 16);
  EXPECT_EQ(0, std::memcmp(first.data(), kAesZero, 16));

  // Across several 4 KiB refills, against libcrypto directly.
  Prg::Seed key;
  for (size_t i = 0; i < key.size(); ++i) key[i] = static_cast<uint8_t>(17 * i + 3);
  Prg keyed = Prg::FromKey(key);
  EXPECT_EQ(Bytes(keyed, 3 * 4096 + 100), ReferenceKeystream(key, 0, 3 * 4096 + 100));
}

TEST(PrgTest, FillIsIndependentOfChunking) {
  Prg a = Prg::FromSeed(7);
  Prg b = Prg::FromSeed(7);
  const auto whole = Bytes(a, 20000);
  std::vector<uint8_t> pieces;
  const size_t sizes[] = {1, 3, 4095, 1, 8, 4096, 5000, 33, 0, 2};
  size_t total = 0;
  for (size_t s : sizes) {
    auto p = Bytes(b, s);
    pieces.insert(pieces.end(), p.begin(), p.end());
    total += s;
  }
  auto rest = Bytes(b, whole.size() - total);
  pieces.insert(pieces.end(), rest.begin(), rest.end());
  EXPECT_EQ(whole, pieces);
}

TEST(PrgTest, MoveKeepsTheStream) {
  Prg a = Prg::FromSeed(9);
  Prg b = Prg::FromSeed(9);
  (void)Bytes(a, 100);
  (void)Bytes(b, 100);
  Prg moved = std::move(a);
  EXPECT_EQ(Bytes(moved, 100), Bytes(b, 100));
  Prg assigned = Prg::FromSeed(1000);
  assigned = std::move(moved);
  EXPECT_EQ(Bytes(assigned, 100), Bytes(b, 100));
}

TEST(PrgTest, NextU64IsLittleEndian) {
  Prg a = Prg::FromSeed(5);
  Prg b = Prg::FromSeed(5);
  const auto bytes = Bytes(a, 8);
  uint64_t expect = 0;
  for (int i = 7; i >= 0; --i) expect = (expect << 8) | bytes[static_cast<size_t>(i)];
  EXPECT_EQ(b.NextU64(), expect);
}

TEST(PrgTest, UniformStaysInRange) {
  Prg prg = Prg::FromSeed(11);
  const uint64_t bounds[] = {1,
                             2,
                             3,
                             7,
                             1000,
                             (uint64_t{1} << 63) + 1,
                             std::numeric_limits<uint64_t>::max() - 1,
                             std::numeric_limits<uint64_t>::max()};
  for (uint64_t bound : bounds) {
    for (int i = 0; i < 2000; ++i) EXPECT_LT(prg.Uniform(bound), bound) << bound;
  }
  for (int i = 0; i < 100; ++i) EXPECT_EQ(prg.Uniform(1), 0u);
}

TEST(PrgTest, UniformIsRoughlyUniform) {
  Prg prg = Prg::FromSeed(12);
  constexpr uint64_t kBound = 10;
  constexpr uint64_t kDraws = 200000;
  std::vector<uint64_t> counts(kBound, 0);
  for (uint64_t i = 0; i < kDraws; ++i) ++counts[prg.Uniform(kBound)];
  EXPECT_LT(ChiSquareUniform(counts, kDraws), kChi2Df9);

  // A bound just above 2^63 rejects almost half the draws; the accepted values must still cover
  // both halves evenly.
  const uint64_t big = (uint64_t{1} << 63) + 12345;
  uint64_t high = 0;
  for (int i = 0; i < 20000; ++i) high += prg.Uniform(big) >= big / 2 ? 1 : 0;
  EXPECT_GT(high, 9400u);
  EXPECT_LT(high, 10600u);
}

TEST(PrgTest, RandomElementIsReducedAndUniform) {
  Prg prg = Prg::FromSeed(13);
  const Field big = Field::Mersenne127();
  std::set<u128> seen;
  for (int i = 0; i < 5000; ++i) {
    const Fp x = prg.RandomElement(big);
    EXPECT_LT(x.v, big.modulus());
    seen.insert(x.v);
  }
  EXPECT_EQ(seen.size(), 5000u);

  auto small = Field::FromModulus(11);
  ASSERT_TRUE(small.ok());
  std::vector<uint64_t> counts(11, 0);
  constexpr uint64_t kDraws = 110000;
  for (uint64_t i = 0; i < kDraws; ++i) {
    const Fp x = prg.RandomElement(*small);
    ASSERT_LT(x.v, 11u);
    ++counts[static_cast<size_t>(x.v)];
  }
  EXPECT_LT(ChiSquareUniform(counts, kDraws), kChi2Df10);
}

TEST(PrgTest, RandomElementTakes32BytesAndReducesWhatTheFieldNeeds) {
  // GF(2^127 - 1): the first 16 of the 32 bytes, reduced; any other field: all 32.
  const Field f = Field::Mersenne127();
  auto g = Field::FromModulus((static_cast<u128>(1) << 126) + 7);
  ASSERT_TRUE(g.ok());
  Prg a = Prg::FromSeed(14);
  Prg b = Prg::FromSeed(14);
  for (int i = 0; i < 10; ++i) {
    const auto bytes = Bytes(a, 32);
    EXPECT_EQ(b.RandomElement(f), f.FromU128(LoadLittleEndian128(bytes.data())));
    const auto more = Bytes(a, 32);
    EXPECT_EQ(b.RandomElement(*g), g->FromUniform256(more.data()));
  }
}

TEST(PrgTest, NextKeyGivesFreshKeys) {
  Prg prg = Prg::FromSeed(15);
  std::set<Prg::Seed> keys;
  for (int i = 0; i < 1000; ++i) keys.insert(prg.NextKey());
  EXPECT_EQ(keys.size(), 1000u);
}

TEST(PrgTest, FromSystemWorks) {
  auto a = Prg::FromSystem();
  auto b = Prg::FromSystem();
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_NE(Bytes(*a, 32), Bytes(*b, 32));
  const Field f = Field::Mersenne127();
  EXPECT_LT(a->RandomElement(f).v, f.modulus());
}

Prg::Seed TestKey(uint8_t salt) {
  Prg::Seed k;
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(salt * 31 + i * 7 + 1);
  return k;
}

std::vector<Fp> Expand(const Prf& prf, const Field& f, uint64_t counter, size_t n) {
  std::vector<Fp> out(n);
  prf.ExpandElements(f, counter, n, out.data());
  return out;
}

// The properties random.h promises of either cipher.
class PrfKindTest : public ::testing::TestWithParam<PrfKind> {};

INSTANTIATE_TEST_SUITE_P(BothCiphers, PrfKindTest,
                         ::testing::Values(PrfKind::kAes128, PrfKind::kChaCha20),
                         [](const auto& info) { return std::string(PrfKindName(info.param)); });

TEST_P(PrfKindTest, DeterministicAndKeySeparated) {
  const Field f = Field::Mersenne127();
  Prf a(TestKey(1), GetParam());
  Prf b(TestKey(1), GetParam());
  Prf c(TestKey(2), GetParam());
  EXPECT_EQ(Expand(a, f, 77, 300), Expand(b, f, 77, 300));
  EXPECT_NE(Expand(a, f, 77, 300), Expand(c, f, 77, 300));
  // Repeated calls on the same object give the same output (no hidden stream state).
  EXPECT_EQ(Expand(a, f, 5, 10), Expand(a, f, 5, 10));
}

TEST_P(PrfKindTest, CounterSeparated) {
  const Field f = Field::Mersenne127();
  Prf prf(TestKey(3), GetParam());
  const uint64_t counters[] = {0, 1, 1000, uint64_t{1} << 63, std::numeric_limits<uint64_t>::max() - 1};
  for (uint64_t c : counters) {
    const auto two = Expand(prf, f, c, 2);
    const auto next = Expand(prf, f, c + 1, 1);
    EXPECT_EQ(two[1], next[0]) << c;
    EXPECT_NE(two[0], two[1]) << c;
  }
  // A long expansion equals the concatenation of short ones (crosses the internal chunking).
  const auto whole = Expand(prf, f, 10, 1000);
  for (size_t i = 0; i < whole.size(); i += 97) EXPECT_EQ(Expand(prf, f, 10 + i, 1)[0], whole[i]);
  std::set<u128> distinct;
  for (Fp x : whole) distinct.insert(x.v);
  EXPECT_EQ(distinct.size(), whole.size());
  // The same in a field of 32 bytes per element, and for integers.
  auto g = Field::FromModulus((static_cast<u128>(1) << 126) + 7);
  ASSERT_TRUE(g.ok());
  const auto wide = Expand(prf, *g, 10, 300);
  for (size_t i = 0; i < wide.size(); i += 31) EXPECT_EQ(Expand(prf, *g, 10 + i, 1)[0], wide[i]);
  std::vector<u128> ints(300), one(1);
  prf.ExpandIntegers(10, ints.size(), 100, ints.data());
  for (size_t i = 0; i < ints.size(); i += 37) {
    prf.ExpandIntegers(10 + i, 1, 100, one.data());
    EXPECT_EQ(one[0], ints[i]);
    EXPECT_LT(ints[i], static_cast<u128>(1) << 100);
  }
}

TEST_P(PrfKindTest, KindsGiveDifferentStreamsFromOneKey) {
  const Field f = Field::Mersenne127();
  const PrfKind other = GetParam() == PrfKind::kAes128 ? PrfKind::kChaCha20 : PrfKind::kAes128;
  Prf a(TestKey(7), GetParam());
  Prf b(TestKey(7), other);
  EXPECT_EQ(a.kind(), GetParam());
  EXPECT_NE(Expand(a, f, 0, 8), Expand(b, f, 0, 8));
  Prg pa = Prg::FromKey(TestKey(7), GetParam());
  Prg pb = Prg::FromKey(TestKey(7), other);
  EXPECT_EQ(pa.kind(), GetParam());
  EXPECT_NE(Bytes(pa, 64), Bytes(pb, 64));
}

// output_bytes: 16 per output in GF(2^127 - 1) and for integers, 32 in any other field; Prg:
// every byte handed out, whatever it is drawn for.
TEST_P(PrfKindTest, CountsTheKeystreamItHandsOut) {
  const Field f = Field::Mersenne127();
  auto g = Field::FromModulus((static_cast<u128>(1) << 126) + 7);
  ASSERT_TRUE(g.ok());
  Prf prf(TestKey(8), GetParam());
  EXPECT_EQ(prf.output_bytes(), 0u);
  (void)Expand(prf, f, 0, 100);
  EXPECT_EQ(prf.output_bytes(), 1600u);
  (void)Expand(prf, *g, 5000, 10);
  EXPECT_EQ(prf.output_bytes(), 1600u + 320u);
  std::vector<u128> ints(7);
  prf.ExpandIntegers(9000, ints.size(), 64, ints.data());
  EXPECT_EQ(prf.output_bytes(), 1600u + 320u + 112u);
  (void)Expand(prf, f, 0, 0);
  EXPECT_EQ(prf.output_bytes(), 2032u);
  Prf moved = std::move(prf);
  EXPECT_EQ(moved.output_bytes(), 2032u);

  Prg prg = Prg::FromSeed(3, 0, GetParam());
  EXPECT_EQ(prg.bytes_drawn(), 0u);
  (void)Bytes(prg, 5);
  (void)prg.NextU64();
  (void)prg.NextKey();
  (void)prg.RandomElement(f);
  EXPECT_EQ(prg.bytes_drawn(), 5u + 8u + 16u + 32u);
  (void)Bytes(prg, 10000);  // across refills
  EXPECT_EQ(prg.bytes_drawn(), 10061u);
}

TEST_P(PrfKindTest, PrgFillIsIndependentOfChunking) {
  Prg a = Prg::FromSeed(7, 0, GetParam());
  Prg b = Prg::FromSeed(7, 0, GetParam());
  const auto whole = Bytes(a, 20000);
  std::vector<uint8_t> pieces;
  for (size_t s : {size_t{1}, size_t{4095}, size_t{4096}, size_t{5000}, size_t{33}}) {
    auto p = Bytes(b, s);
    pieces.insert(pieces.end(), p.begin(), p.end());
  }
  auto rest = Bytes(b, whole.size() - pieces.size());
  pieces.insert(pieces.end(), rest.begin(), rest.end());
  EXPECT_EQ(whole, pieces);
}

TEST(PrfKindNames, RoundTrip) {
  for (PrfKind k : {PrfKind::kAes128, PrfKind::kChaCha20}) {
    EXPECT_EQ(PrfKindFromName(PrfKindName(k)), k);
  }
  EXPECT_EQ(std::string(PrfKindName(PrfKind::kAes128)), "aes");
  EXPECT_EQ(std::string(PrfKindName(PrfKind::kChaCha20)), "chacha20");
  EXPECT_FALSE(PrfKindFromName("AES").has_value());
  EXPECT_FALSE(PrfKindFromName("chacha").has_value());
  EXPECT_FALSE(PrfKindFromName("").has_value());
}

// ChaCha20 from libcrypto directly: the key SHA-256(label || key), the keystream of 64-byte
// block `block` of nonce (block >> 32, domain, 0) on, `n` bytes (within one 2^32-block run).
std::vector<uint8_t> ReferenceChaCha(const char* label, const Prg::Seed& key, uint64_t block,
                                     uint32_t domain, size_t n) {
  std::vector<uint8_t> input(label, label + std::strlen(label));
  input.insert(input.end(), key.begin(), key.end());
  uint8_t k[SHA256_DIGEST_LENGTH];
  EXPECT_EQ(EVP_Digest(input.data(), input.size(), k, nullptr, EVP_sha256(), nullptr), 1);
  uint8_t iv[16] = {};
  const uint32_t words[3] = {static_cast<uint32_t>(block), static_cast<uint32_t>(block >> 32),
                             domain};
  for (int w = 0; w < 3; ++w) {
    for (int i = 0; i < 4; ++i) iv[4 * w + i] = static_cast<uint8_t>(words[w] >> (8 * i));
  }
  std::vector<uint8_t> out(n, 0);
  EVP_CIPHER_CTX* ctx = EVP_CIPHER_CTX_new();
  EXPECT_EQ(EVP_EncryptInit_ex2(ctx, EVP_chacha20(), k, iv, nullptr), 1);
  int outl = 0;
  EXPECT_EQ(EVP_EncryptUpdate(ctx, out.data(), &outl, out.data(), static_cast<int>(n)), 1);
  EVP_CIPHER_CTX_free(ctx);
  return out;
}

constexpr const char* kPrgLabel = "privauction prg chacha20 v1";
constexpr const char* kPrfLabel = "privauction prf chacha20 v1";

TEST(ChaChaPrgTest, StreamIsChaCha20OfTheDerivedKeyFromBlockZero) {
  // RFC 8439, 2.3.2 test vector of the block function, through the same EVP call the
  // reference uses: key 00..1f, nonce 000000090000004a00000000, counter 1.
  uint8_t key[32];
  for (int i = 0; i < 32; ++i) key[i] = static_cast<uint8_t>(i);
  const uint8_t iv[16] = {1, 0, 0, 0, 0, 0, 0, 0x09, 0, 0, 0, 0x4a, 0, 0, 0, 0};
  uint8_t ks[64] = {};
  EVP_CIPHER_CTX* ctx = EVP_CIPHER_CTX_new();
  ASSERT_EQ(EVP_EncryptInit_ex2(ctx, EVP_chacha20(), key, iv, nullptr), 1);
  int outl = 0;
  ASSERT_EQ(EVP_EncryptUpdate(ctx, ks, &outl, ks, 64), 1);
  EVP_CIPHER_CTX_free(ctx);
  const uint8_t want[16] = {0x10, 0xf1, 0xe7, 0xe4, 0xd1, 0x3b, 0x59, 0x15,
                            0x50, 0x0f, 0xdd, 0x1f, 0xa3, 0x20, 0x71, 0xc4};
  EXPECT_EQ(0, std::memcmp(ks, want, 16));

  Prg::Seed k;
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(17 * i + 3);
  Prg prg = Prg::FromKey(k, PrfKind::kChaCha20);
  EXPECT_EQ(Bytes(prg, 3 * 4096 + 100), ReferenceChaCha(kPrgLabel, k, 0, 0, 3 * 4096 + 100));
  // FromSeed: the same SHA-256 seed expansion as AES, then the ChaCha20 key from that.
  Prg a = Prg::FromSeed(42, 1, PrfKind::kChaCha20);
  Prg b = Prg::FromSeed(42, 1, PrfKind::kChaCha20);
  EXPECT_EQ(Bytes(a, 5000), Bytes(b, 5000));
}

TEST(ChaChaPrfTest, OutputsAreTheirBytesOfTheStreamOfTheirWidth) {
  const Field f = Field::Mersenne127();
  auto g = Field::FromModulus((static_cast<u128>(1) << 126) + 7);
  ASSERT_TRUE(g.ok());
  const Prg::Seed key = TestKey(4);
  Prf prf(key, PrfKind::kChaCha20);
  // Counters at the start, mid-block, near 2^32 blocks (where the counter word wraps into the
  // nonce word: 16-byte outputs at c = 2^34, 32-byte ones at c = 2^33) and at the top.
  const uint64_t counters[] = {0, 3, 5, (uint64_t{1} << 34) - 6, (uint64_t{1} << 33) - 3,
                               uint64_t{1} << 62, std::numeric_limits<uint64_t>::max() - 11};
  for (uint64_t c : counters) {
    constexpr size_t kN = 12;
    const auto got = Expand(prf, f, c, kN);
    const auto wide = Expand(prf, *g, c, kN);
    std::vector<u128> ints(kN);
    prf.ExpandIntegers(c, kN, 127, ints.data());
    for (size_t i = 0; i < kN; ++i) {
      const u128 p16 = (static_cast<u128>(c) + i) * 16, p32 = (static_cast<u128>(c) + i) * 32;
      const auto b16 = ReferenceChaCha(kPrfLabel, key, static_cast<uint64_t>(p16 / 64), 16, 64);
      const auto b32 = ReferenceChaCha(kPrfLabel, key, static_cast<uint64_t>(p32 / 64), 32, 64);
      const uint8_t* x16 = b16.data() + static_cast<size_t>(p16 % 64);
      const uint8_t* x32 = b32.data() + static_cast<size_t>(p32 % 64);
      EXPECT_EQ(got[i], f.FromU128(LoadLittleEndian128(x16))) << c << "+" << i;
      EXPECT_EQ(wide[i], g->FromUniform256(x32)) << c << "+" << i;
      EXPECT_EQ(ints[i], LoadLittleEndian128(x16) & ((static_cast<u128>(1) << 127) - 1));
    }
  }
  // A long run is one contiguous stream (across the 4 KiB chunks).
  const auto run = ReferenceChaCha(kPrfLabel, key, 0, 16, 16 * 1000);
  const auto whole = Expand(prf, f, 0, 1000);
  for (size_t i = 0; i < whole.size(); ++i) {
    ASSERT_EQ(whole[i], f.FromU128(LoadLittleEndian128(run.data() + 16 * i))) << i;
  }
}

TEST(PrfTest, ElementsComeFromTheBlocksOfTheirCounters) {
  const Field f = Field::Mersenne127();
  auto big = Field::FromString("170141183460469231731687303715884105727");  // 2^127 - 1, parsed
  ASSERT_TRUE(big.ok());
  auto generic = Field::FromModulus((static_cast<u128>(1) << 126) + 7);  // a prime, not Mersenne
  ASSERT_TRUE(generic.ok());
  const Prg::Seed key = TestKey(4);
  Prf prf(key);
  const uint64_t counters[] = {0, 3, uint64_t{1} << 62, (uint64_t{1} << 63) + 5,
                               std::numeric_limits<uint64_t>::max() - 3};
  for (uint64_t c : counters) {
    // GF(2^127 - 1): the first 16 bytes of each counter's 32.
    const auto got = Expand(prf, f, c, 3);
    const auto ks = ReferenceKeystream(key, static_cast<u128>(c) * 2, 3 * 32);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(got[i], f.FromU128(LoadLittleEndian128(ks.data() + 32 * i))) << c;
    }
    EXPECT_EQ(Expand(prf, *big, c, 3), got) << "the Mersenne field however it is made";
    // Any other field: 32 bytes per element.
    const auto g = Expand(prf, *generic, c, 3);
    for (size_t i = 0; i < 3; ++i) EXPECT_EQ(g[i], generic->FromUniform256(ks.data() + 32 * i));
  }
  // Counter 0 is the Prg stream of the same key, in both layouts.
  Prg prg = Prg::FromKey(key);
  const auto got = Expand(prf, f, 0, 4);
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(got[i], prg.RandomElement(f));
  Prg prg2 = Prg::FromKey(key);
  const auto g = Expand(prf, *generic, 0, 4);
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(g[i], prg2.RandomElement(*generic));
}

TEST(Uint128Test, LittleEndianLoadAndStore) {
  uint8_t b[16];
  for (int i = 0; i < 16; ++i) b[i] = static_cast<uint8_t>(0xa0 + i);
  u128 want = 0;
  for (int i = 15; i >= 0; --i) want = (want << 8) | b[i];
  EXPECT_EQ(LoadLittleEndian128(b), want);
  uint8_t back[16] = {};
  StoreLittleEndian128(want, back);
  EXPECT_EQ(0, std::memcmp(back, b, 16));
}

TEST_P(PrfKindTest, SmallFieldOutputsAreReduced) {
  auto f = Field::FromModulus(13);
  ASSERT_TRUE(f.ok());
  Prf prf(TestKey(5), GetParam());
  for (Fp x : Expand(prf, *f, 0, 1000)) EXPECT_LT(x.v, 13u);
}

TEST_P(PrfKindTest, ConcurrentCallsAgreeWithSerialOnes) {
  const Field f = Field::Mersenne127();
  std::vector<Prf> prfs;
  for (uint8_t i = 0; i < 4; ++i) {
    prfs.emplace_back(TestKey(static_cast<uint8_t>(10 + i)), GetParam());
  }
  std::vector<std::vector<Fp>> serial;
  for (const Prf& p : prfs) serial.push_back(Expand(p, f, 123, 500));

  // Eight threads, two per Prf, so calls on the same object overlap too.
  std::vector<std::thread> threads;
  std::vector<int> mismatches(8, 0);
  for (int th = 0; th < 8; ++th) {
    threads.emplace_back([&, th] {
      const Prf& p = prfs[static_cast<size_t>(th % 4)];
      for (int rep = 0; rep < 200; ++rep) {
        if (Expand(p, f, 123, 500) != serial[static_cast<size_t>(th % 4)]) ++mismatches[th];
      }
    });
  }
  for (auto& t : threads) t.join();
  for (int m : mismatches) EXPECT_EQ(m, 0);
}

TEST(SecureWipeTest, Zeroes) {
  std::array<uint8_t, 33> buf;
  buf.fill(0xab);
  SecureWipe(buf.data(), buf.size());
  for (uint8_t b : buf) EXPECT_EQ(b, 0);
  SecureWipe(nullptr, 0);
}

}  // namespace
}  // namespace privauction
