// Prg: AES-128-CTR or ChaCha20 DRBG over libcrypto's EVP interface; Prf: the keyed PRF over
// counters of the same ciphers. See random.h.
#include "privauction/random.h"

#include <cassert>
#include <functional>

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/rand.h>
#include <openssl/sha.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cassert>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <optional>
#include <string_view>

namespace privauction {

namespace {

constexpr size_t kPrgBufferBytes = 4096;   // keystream refilled 4 KiB at a time
constexpr size_t kPrfChunkBytes = 4096;  // keystream per EVP call in Prf::Expand
constexpr size_t kBytesPerElement = 32;  // FromUniform256 input
constexpr size_t kChaChaBlock = 64;  // bytes of one ChaCha20 block

// SHA-256 domain labels of the ChaCha20 keys (random.h, PrfKind); no terminating NUL.
constexpr std::string_view kPrgChaChaLabel = "privauction prg chacha20 v1";
constexpr std::string_view kPrfChaChaLabel = "privauction prf chacha20 v1";
using ChaChaKey = std::array<uint8_t, 32>;

[[noreturn]] void CryptoFailure(const char* what) {
  // A cipher on a fixed-size key and IV can only fail on allocation failure or a broken
  // libcrypto; there is no sensible way to continue producing randomness.
  std::fprintf(stderr, "privauction: fatal libcrypto failure in %s\n", what);
  std::abort();
}

EVP_CIPHER_CTX* NewAesCtrCtx(const uint8_t key[16], const uint8_t iv[16]) {
  EVP_CIPHER_CTX* ctx = EVP_CIPHER_CTX_new();
  if (ctx == nullptr) CryptoFailure("EVP_CIPHER_CTX_new");
  if (EVP_EncryptInit_ex2(ctx, EVP_aes_128_ctr(), key, iv, nullptr) != 1) {
    EVP_CIPHER_CTX_free(ctx);
    CryptoFailure("EVP_EncryptInit_ex2");
  }
  return ctx;
}

// AES-128 on whole blocks (no padding): the PRF encrypts its own counter blocks, which is the
// CTR keystream of exactly the blocks it needs.
EVP_CIPHER_CTX* NewAesEcbCtx(const uint8_t key[16]) {
  EVP_CIPHER_CTX* ctx = EVP_CIPHER_CTX_new();
  if (ctx == nullptr) CryptoFailure("EVP_CIPHER_CTX_new");
  if (EVP_EncryptInit_ex2(ctx, EVP_aes_128_ecb(), key, nullptr, nullptr) != 1 ||
      EVP_CIPHER_CTX_set_padding(ctx, 0) != 1) {
    EVP_CIPHER_CTX_free(ctx);
    CryptoFailure("EVP_EncryptInit_ex2(ecb)");
  }
  return ctx;
}

// SHA-256(label || key): the 32-byte ChaCha20 key of a 16-byte key.
ChaChaKey DeriveChaChaKey(std::string_view label, const Prg::Seed& key) {
  uint8_t input[64];
  static_assert(sizeof(input) >= kPrfChaChaLabel.size() + 16 &&
                sizeof(input) >= kPrgChaChaLabel.size() + 16);
  std::memcpy(input, label.data(), label.size());
  std::memcpy(input + label.size(), key.data(), key.size());
  const size_t len = label.size() + key.size();
  ChaChaKey out;
  unsigned int digest_len = 0;
  if (EVP_Digest(input, len, out.data(), &digest_len, EVP_sha256(), nullptr) != 1 ||
      digest_len != out.size()) {
    CryptoFailure("EVP_Digest(SHA-256)");
  }
  SecureWipe(input, sizeof(input));
  return out;
}

// EVP_chacha20's IV: LE32 block counter, then a 96-bit nonce of three LE32 words. The 64-bit
// block index takes the counter and the first nonce word; `domain` is the second nonce word.
void ChaChaIv(uint64_t block, uint32_t domain, uint8_t iv[16]) {
  const uint32_t words[4] = {static_cast<uint32_t>(block), static_cast<uint32_t>(block >> 32),
                             domain, 0};
  for (int w = 0; w < 4; ++w) {
    for (int i = 0; i < 4; ++i) iv[4 * w + i] = static_cast<uint8_t>(words[w] >> (8 * i));
  }
}

EVP_CIPHER_CTX* NewChaChaCtx(const ChaChaKey& key) {
  EVP_CIPHER_CTX* ctx = EVP_CIPHER_CTX_new();
  if (ctx == nullptr) CryptoFailure("EVP_CIPHER_CTX_new");
  const uint8_t zero_iv[16] = {};
  if (EVP_EncryptInit_ex2(ctx, EVP_chacha20(), key.data(), zero_iv, nullptr) != 1) {
    EVP_CIPHER_CTX_free(ctx);
    CryptoFailure("EVP_EncryptInit_ex2(chacha20)");
  }
  return ctx;
}

// Moves a keyed ChaCha20 context to the start of `block` (key kept).
void ChaChaSeek(EVP_CIPHER_CTX* ctx, uint64_t block, uint32_t domain) {
  uint8_t iv[16];
  ChaChaIv(block, domain, iv);
  if (EVP_EncryptInit_ex2(ctx, nullptr, nullptr, iv, nullptr) != 1) {
    CryptoFailure("EVP_EncryptInit_ex2(chacha20 iv)");
  }
}

// Encrypts `len` zero bytes in place: `buf` receives the keystream.
void Keystream(EVP_CIPHER_CTX* ctx, uint8_t* buf, size_t len) {
  std::memset(buf, 0, len);
  size_t done = 0;
  while (done < len) {
    const size_t step = std::min<size_t>(len - done, size_t{1} << 30);
    int outl = 0;
    if (EVP_EncryptUpdate(ctx, buf + done, &outl, buf + done, static_cast<int>(step)) != 1 ||
        outl != static_cast<int>(step)) {
      CryptoFailure("EVP_EncryptUpdate");
    }
    done += step;
  }
}

// The 16-byte big-endian encoding of a 128-bit block index (the CTR IV).
void BigEndianIv(u128 block, uint8_t iv[16]) {
  uint64_t hi = static_cast<uint64_t>(block >> 64), lo = static_cast<uint64_t>(block);
  if constexpr (std::endian::native == std::endian::little) {
    hi = __builtin_bswap64(hi);
    lo = __builtin_bswap64(lo);
  }
  std::memcpy(iv, &hi, 8);
  std::memcpy(iv + 8, &lo, 8);
}

}  // namespace

void SecureWipe(void* p, size_t n) {
  if (p != nullptr && n > 0) OPENSSL_cleanse(p, n);
}

const char* PrfKindName(PrfKind kind) {
  switch (kind) {
    case PrfKind::kAes128: return "aes";
    case PrfKind::kChaCha20: return "chacha20";
  }
  return "?";
}

std::optional<PrfKind> PrfKindFromName(std::string_view name) {
  if (name == "aes") return PrfKind::kAes128;
  if (name == "chacha20") return PrfKind::kChaCha20;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Prg

struct Prg::Impl {
  PrfKind kind = PrfKind::kAes128;
  EVP_CIPHER_CTX* ctx = nullptr;
  alignas(16) uint8_t buf[kPrgBufferBytes];
  size_t pos = kPrgBufferBytes;  // next unread byte of buf
  uint64_t next_block = 0;       // ChaCha20: the 64-byte block the next refill starts at
  uint64_t drawn = 0;            // bytes handed out

  ~Impl() {
    if (ctx != nullptr) EVP_CIPHER_CTX_free(ctx);  // frees (and clears) the key schedule
    SecureWipe(buf, sizeof(buf));
  }
};

Prg::Prg(const Seed& key, PrfKind kind) : impl_(std::make_unique<Impl>()) {
  impl_->kind = kind;
  if (kind == PrfKind::kChaCha20) {
    ChaChaKey k = DeriveChaChaKey(kPrgChaChaLabel, key);
    impl_->ctx = NewChaChaCtx(k);
    SecureWipe(k.data(), k.size());
    return;
  }
  const uint8_t zero_iv[16] = {};
  impl_->ctx = NewAesCtrCtx(key.data(), zero_iv);
}

Prg::Prg(Prg&&) noexcept = default;
Prg& Prg::operator=(Prg&&) noexcept = default;
Prg::~Prg() = default;

Result<Prg> Prg::FromSystem(PrfKind kind) {
  Seed key{};
  if (RAND_bytes(key.data(), static_cast<int>(key.size())) != 1) {
    SecureWipe(key.data(), key.size());
    return Status::Internal("RAND_bytes failed: the system CSPRNG is unavailable");
  }
  Prg prg(key, kind);
  SecureWipe(key.data(), key.size());
  return prg;
}

Prg Prg::FromSeed(uint64_t seed, uint64_t label, PrfKind kind) {
  uint8_t input[16];
  for (int i = 0; i < 8; ++i) {
    input[i] = static_cast<uint8_t>(seed >> (8 * i));
    input[8 + i] = static_cast<uint8_t>(label >> (8 * i));
  }
  uint8_t digest[SHA256_DIGEST_LENGTH];
  unsigned int digest_len = 0;
  if (EVP_Digest(input, sizeof(input), digest, &digest_len, EVP_sha256(), nullptr) != 1 ||
      digest_len != SHA256_DIGEST_LENGTH) {
    CryptoFailure("EVP_Digest(SHA-256)");
  }
  Seed key;
  std::memcpy(key.data(), digest, key.size());
  SecureWipe(digest, sizeof(digest));
  SecureWipe(input, sizeof(input));
  Prg prg(key, kind);
  SecureWipe(key.data(), key.size());
  return prg;
}

Prg Prg::FromKey(const Seed& key, PrfKind kind) { return Prg(key, kind); }

PrfKind Prg::kind() const { return impl_->kind; }
uint64_t Prg::bytes_drawn() const { return impl_->drawn; }

void Prg::Refill() {
  if (impl_->kind == PrfKind::kChaCha20) {
    // Positioned explicitly, so the 32-bit block counter never wraps inside libcrypto: a refill
    // is 64 blocks and 2^32 is a multiple of 64.
    static_assert(kPrgBufferBytes % kChaChaBlock == 0 &&
                  ((uint64_t{1} << 32) % (kPrgBufferBytes / kChaChaBlock)) == 0);
    ChaChaSeek(impl_->ctx, impl_->next_block, 0);
    impl_->next_block += kPrgBufferBytes / kChaChaBlock;
  }
  Keystream(impl_->ctx, impl_->buf, kPrgBufferBytes);
  impl_->pos = 0;
}

void Prg::Fill(uint8_t* out, size_t n) {
  impl_->drawn += n;
  while (n > 0) {
    if (impl_->pos == kPrgBufferBytes) Refill();
    const size_t take = std::min(n, kPrgBufferBytes - impl_->pos);
    std::memcpy(out, impl_->buf + impl_->pos, take);
    // Consumed keystream is not kept around.
    std::memset(impl_->buf + impl_->pos, 0, take);
    impl_->pos += take;
    out += take;
    n -= take;
  }
}

uint64_t Prg::NextU64() {
  uint8_t b[8];
  Fill(b, sizeof(b));
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | b[i];
  return v;
}

uint64_t Prg::Uniform(uint64_t bound) {
  assert(bound > 0);
  if (bound <= 1) return 0;
  // Accept x >= 2^64 mod bound: the accepted range has a multiple of `bound` values.
  const uint64_t threshold = (0 - bound) % bound;
  for (;;) {
    const uint64_t x = NextU64();
    if (x >= threshold) return x % bound;
  }
}

Fp Prg::RandomElement(const Field& f) {
  uint8_t b[kBytesPerElement];
  Fill(b, sizeof(b));
  // GF(2^127 - 1) uses the first 16 bytes (as Prf::ExpandElements), any other field all 32.
  const Fp r = f.is_mersenne127() ? f.FromU128(LoadLittleEndian128(b)) : f.FromUniform256(b);
  SecureWipe(b, sizeof(b));
  return r;
}

Prg::Seed Prg::NextKey() {
  Seed k;
  Fill(k.data(), k.size());
  return k;
}

// ---------------------------------------------------------------------------------------------
// Prf

struct Prf::Impl {
  PrfKind kind = PrfKind::kAes128;
  // The cipher key: the 16-byte key itself (AES), or the 32 bytes derived from it (ChaCha20).
  ChaChaKey key{};
  // A context keyed once; used by whichever call holds `mu`. A call that finds it busy (another
  // thread is expanding with the same Prf) keys a private context instead, so const calls never
  // block each other and never share cipher state.
  EVP_CIPHER_CTX* ctx = nullptr;
  std::mutex mu;
  std::atomic<uint64_t> bytes{0};  // keystream bytes handed out

  EVP_CIPHER_CTX* NewCtx() const {
    return kind == PrfKind::kChaCha20 ? NewChaChaCtx(key) : NewAesEcbCtx(key.data());
  }
  ~Impl() {
    if (ctx != nullptr) EVP_CIPHER_CTX_free(ctx);
    SecureWipe(key.data(), key.size());
  }
};

Prf::Prf(const Prg::Seed& key, PrfKind kind) : impl_(std::make_unique<Impl>()) {
  impl_->kind = kind;
  if (kind == PrfKind::kChaCha20) {
    impl_->key = DeriveChaChaKey(kPrfChaChaLabel, key);
  } else {
    std::copy(key.begin(), key.end(), impl_->key.begin());
  }
  impl_->ctx = impl_->NewCtx();
}

Prf::Prf(Prf&&) noexcept = default;
Prf& Prf::operator=(Prf&&) noexcept = default;
Prf::~Prf() = default;

PrfKind Prf::kind() const { return impl_->kind; }
uint64_t Prf::output_bytes() const { return impl_->bytes.load(std::memory_order_relaxed); }

namespace {

// AES-128: element i takes the first stride / 16 blocks of counter + i: 2 (counter + i) (+ 1).
void ExpandAes(EVP_CIPHER_CTX* ctx, uint64_t counter, size_t n, size_t stride,
               const std::function<void(size_t, size_t, const uint8_t*)>& sink) {
  const size_t blocks = stride / 16;
  alignas(16) uint8_t buf[kPrfChunkBytes];
  const size_t per_chunk = kPrfChunkBytes / stride;
  size_t done = 0;
  while (done < n) {
    const size_t m = std::min(n - done, per_chunk);
    for (size_t i = 0; i < m; ++i) {
      const u128 first = (static_cast<u128>(counter) + done + i) * 2;
      for (size_t j = 0; j < blocks; ++j) BigEndianIv(first + j, buf + stride * i + 16 * j);
    }
    int outl = 0;
    if (EVP_EncryptUpdate(ctx, buf, &outl, buf, static_cast<int>(m * stride)) != 1 ||
        outl != static_cast<int>(m * stride)) {
      CryptoFailure("EVP_EncryptUpdate(ecb)");
    }
    sink(done, m, buf);
    done += m;
  }
  SecureWipe(buf, std::min(n, per_chunk) * stride);
}

// ChaCha20: element i is bytes [stride (counter + i), stride (counter + i + 1)) of the stream
// of domain `stride` (random.h). An element never straddles a 64-byte block (stride divides
// 64), and no call to libcrypto crosses a multiple of 2^32 blocks (the 32-bit counter word).
void ExpandChaCha(EVP_CIPHER_CTX* ctx, uint64_t counter, size_t n, size_t stride,
                  const std::function<void(size_t, size_t, const uint8_t*)>& sink) {
  alignas(16) uint8_t buf[kPrfChunkBytes + kChaChaBlock];
  size_t used = 0;
  size_t done = 0;
  while (done < n) {
    const u128 pos = (static_cast<u128>(counter) + done) * stride;  // < 2^69
    const uint64_t block = static_cast<uint64_t>(pos >> 6);                  // pos / 64
    const size_t skip = static_cast<size_t>(static_cast<uint64_t>(pos) & 63);  // pos % 64
    size_t m = std::min(n - done, kPrfChunkBytes / stride);
    uint64_t blocks = (skip + m * stride + kChaChaBlock - 1) / kChaChaBlock;
    const uint64_t room = (uint64_t{1} << 32) - (block & 0xffffffffu);
    if (blocks > room) {
      blocks = room;
      m = static_cast<size_t>(blocks * kChaChaBlock - skip) / stride;  // >= 1
    }
    ChaChaSeek(ctx, block, static_cast<uint32_t>(stride));
    const size_t len = static_cast<size_t>(blocks * kChaChaBlock);
    Keystream(ctx, buf, len);
    used = std::max(used, len);
    sink(done, m, buf + skip);
    done += m;
  }
  SecureWipe(buf, used);
}

}  // namespace

void Prf::Expand(uint64_t counter, size_t n, size_t stride,
                 const std::function<void(size_t, size_t, const uint8_t*)>& sink) const {
  if (n == 0) return;
  std::unique_lock<std::mutex> lock(impl_->mu, std::try_to_lock);
  EVP_CIPHER_CTX* ctx = lock.owns_lock() ? impl_->ctx : impl_->NewCtx();
  const bool own = !lock.owns_lock();
  if (impl_->kind == PrfKind::kChaCha20) {
    ExpandChaCha(ctx, counter, n, stride, sink);
  } else {
    ExpandAes(ctx, counter, n, stride, sink);
  }
  impl_->bytes.fetch_add(static_cast<uint64_t>(n) * stride, std::memory_order_relaxed);
  if (own) EVP_CIPHER_CTX_free(ctx);
}

void Prf::ExpandElements(const Field& f, uint64_t counter, size_t n, Fp* out) const {
  if (f.is_mersenne127()) {
    Expand(counter, n, 16, [&](size_t first, size_t m, const uint8_t* b) {
      for (size_t i = 0; i < m; ++i) out[first + i] = f.FromU128(LoadLittleEndian128(b + 16 * i));
    });
    return;
  }
  Expand(counter, n, kBytesPerElement, [&](size_t first, size_t m, const uint8_t* b) {
    for (size_t i = 0; i < m; ++i) out[first + i] = f.FromUniform256(b + kBytesPerElement * i);
  });
}

void Prf::ExpandIntegers(uint64_t counter, size_t n, int bits, u128* out) const {
  assert(bits >= 1 && bits <= 127);
  const u128 mask = (static_cast<u128>(1) << bits) - 1;
  Expand(counter, n, 16, [&](size_t first, size_t m, const uint8_t* b) {
    for (size_t i = 0; i < m; ++i) out[first + i] = LoadLittleEndian128(b + 16 * i) & mask;
  });
}

}  // namespace privauction
