// Prg: AES-128-CTR DRBG over libcrypto's EVP interface; Prf: AES-128-CTR keyed PRF over block
// indices. See random.h.
#include "privauction/random.h"

#include <cassert>
#include <functional>

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/rand.h>
#include <openssl/sha.h>

#include <algorithm>
#include <cassert>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace privauction {

namespace {

constexpr size_t kPrgBufferBytes = 4096;   // keystream refilled 4 KiB at a time
constexpr size_t kPrfChunkElements = 128;  // elements per EVP call in ExpandElements
constexpr size_t kBytesPerElement = 32;    // FromUniform256 input

[[noreturn]] void CryptoFailure(const char* what) {
  // AES-CTR on a fixed-size key and IV can only fail on allocation failure or a broken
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
  for (int i = 15; i >= 0; --i) {
    iv[i] = static_cast<uint8_t>(block);
    block >>= 8;
  }
}

}  // namespace

void SecureWipe(void* p, size_t n) {
  if (p != nullptr && n > 0) OPENSSL_cleanse(p, n);
}

// ---------------------------------------------------------------------------------------------
// Prg

struct Prg::Impl {
  EVP_CIPHER_CTX* ctx = nullptr;
  alignas(16) uint8_t buf[kPrgBufferBytes];
  size_t pos = kPrgBufferBytes;  // next unread byte of buf

  ~Impl() {
    if (ctx != nullptr) EVP_CIPHER_CTX_free(ctx);  // frees (and clears) the key schedule
    SecureWipe(buf, sizeof(buf));
  }
};

Prg::Prg(const Seed& key) : impl_(std::make_unique<Impl>()) {
  const uint8_t zero_iv[16] = {};
  impl_->ctx = NewAesCtrCtx(key.data(), zero_iv);
}

Prg::Prg(Prg&&) noexcept = default;
Prg& Prg::operator=(Prg&&) noexcept = default;
Prg::~Prg() = default;

Result<Prg> Prg::FromSystem() {
  Seed key{};
  if (RAND_bytes(key.data(), static_cast<int>(key.size())) != 1) {
    SecureWipe(key.data(), key.size());
    return Status::Internal("RAND_bytes failed: the system CSPRNG is unavailable");
  }
  Prg prg(key);
  SecureWipe(key.data(), key.size());
  return prg;
}

Prg Prg::FromSeed(uint64_t seed, uint64_t label) {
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
  Prg prg(key);
  SecureWipe(key.data(), key.size());
  return prg;
}

Prg Prg::FromKey(const Seed& key) { return Prg(key); }

void Prg::Refill() {
  Keystream(impl_->ctx, impl_->buf, kPrgBufferBytes);
  impl_->pos = 0;
}

void Prg::Fill(uint8_t* out, size_t n) {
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
  const Fp r = f.FromUniform256(b);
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
  Prg::Seed key{};
  // A context keyed once; used by whichever call holds `mu`. A call that finds it busy (another
  // thread is expanding with the same Prf) keys a private context instead, so const calls never
  // block each other and never share cipher state.
  EVP_CIPHER_CTX* ctx = nullptr;
  std::mutex mu;

  ~Impl() {
    if (ctx != nullptr) EVP_CIPHER_CTX_free(ctx);
    SecureWipe(key.data(), key.size());
  }
};

Prf::Prf(const Prg::Seed& key) : impl_(std::make_unique<Impl>()) {
  impl_->key = key;
  const uint8_t zero_iv[16] = {};
  impl_->ctx = NewAesCtrCtx(key.data(), zero_iv);
}

Prf::Prf(Prf&&) noexcept = default;
Prf& Prf::operator=(Prf&&) noexcept = default;
Prf::~Prf() = default;

void Prf::Expand(uint64_t counter, size_t n,
                 const std::function<void(size_t, const uint8_t*)>& sink) const {
  if (n == 0) return;
  uint8_t iv[16];
  BigEndianIv(static_cast<u128>(counter) * 2, iv);

  std::unique_lock<std::mutex> lock(impl_->mu, std::try_to_lock);
  EVP_CIPHER_CTX* ctx = nullptr;
  bool own = false;
  if (lock.owns_lock()) {
    ctx = impl_->ctx;
    // Same key and cipher: only the IV (and the CTR position) is reset.
    if (EVP_EncryptInit_ex2(ctx, nullptr, nullptr, iv, nullptr) != 1) {
      CryptoFailure("EVP_EncryptInit_ex2(iv)");
    }
  } else {
    ctx = NewAesCtrCtx(impl_->key.data(), iv);
    own = true;
  }

  alignas(16) uint8_t buf[kPrfChunkElements * kBytesPerElement];
  size_t done = 0;
  while (done < n) {
    const size_t m = std::min(n - done, kPrfChunkElements);
    Keystream(ctx, buf, m * kBytesPerElement);
    for (size_t i = 0; i < m; ++i) sink(done + i, buf + i * kBytesPerElement);
    done += m;
  }
  SecureWipe(buf, std::min(n, kPrfChunkElements) * kBytesPerElement);
  if (own) EVP_CIPHER_CTX_free(ctx);
}

void Prf::ExpandElements(const Field& f, uint64_t counter, size_t n, Fp* out) const {
  Expand(counter, n, [&](size_t i, const uint8_t* b) { out[i] = f.FromUniform256(b); });
}

void Prf::ExpandIntegers(uint64_t counter, size_t n, int bits, u128* out) const {
  assert(bits >= 1 && bits <= 127);
  const u128 mask = (static_cast<u128>(1) << bits) - 1;
  Expand(counter, n, [&](size_t i, const uint8_t* b) {
    u128 v = 0;
    for (int k = 15; k >= 0; --k) v = (v << 8) | b[k];
    out[i] = v & mask;
  });
}

}  // namespace privauction
