// Cryptographic randomness for one party: a DRBG (AES-128-CTR or ChaCha20, libcrypto) seeded
// from the system CSPRNG (OpenSSL RAND_bytes), or from a fixed seed for reproducible tests and
// the simulator, and a keyed PRF over the same cipher. Not thread-safe: one Prg per party (per
// thread).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string_view>
#include <tuple>
#include <vector>

#include "privauction/field.h"
#include "privauction/status.h"

namespace privauction {

// The cipher under the Prg and the Prf, one choice for a whole fleet (EngineOptions::prf, the
// daemon's [auction] prf, carried in the session proposal). Keys stay 16 bytes either way.
//   kAes128: AES-128 (CTR for the Prg; the blocks of each counter for the Prf). Fast where the
//     CPU has AES instructions (x86 AES-NI, ARMv8 Crypto Extensions).
//   kChaCha20: ChaCha20 (RFC 8439 block function), keyed with SHA-256(label || key), the label
//     naming the use ("privauction prg chacha20 v1" or "privauction prf chacha20 v1", no NUL):
//     a 256-bit key with the 128 bits of entropy of the 16-byte key. Fast in software: the
//     choice for CPUs without AES instructions (Raspberry Pi 4, Pi Zero 2 W).
// Both give elements and integers from the same bytes the same way (FromU128 of 16 bytes in
// GF(2^127 - 1), FromUniform256 of 32 elsewhere); only the keystream differs.
enum class PrfKind { kAes128, kChaCha20 };
// "aes" | "chacha20": the names of configs, flags and the session proposal.
const char* PrfKindName(PrfKind kind);
std::optional<PrfKind> PrfKindFromName(std::string_view name);

class Prg {
 public:
  using Seed = std::array<uint8_t, 16>;

  // Seeded from RAND_bytes. Fails only if the system CSPRNG fails.
  static Result<Prg> FromSystem(PrfKind kind = PrfKind::kAes128);
  // Deterministic stream for tests and simulation (seed expanded by SHA-256 with the label).
  static Prg FromSeed(uint64_t seed, uint64_t label = 0, PrfKind kind = PrfKind::kAes128);
  // AES: the AES-128-CTR keystream of `key` from IV 0. ChaCha20: the ChaCha20 keystream of
  // the derived key (see PrfKind) from block 0, nonce 0.
  static Prg FromKey(const Seed& key, PrfKind kind = PrfKind::kAes128);

  Prg(Prg&&) noexcept;
  Prg& operator=(Prg&&) noexcept;
  ~Prg();

  void Fill(uint8_t* out, size_t n);
  uint64_t NextU64();
  // Uniform in [0, bound), bound > 0, without modulo bias.
  uint64_t Uniform(uint64_t bound);
  Fp RandomElement(const Field& f);
  Seed NextKey();  // 16 fresh bytes, e.g. a PRSS subset key

  PrfKind kind() const;
  // Bytes handed out so far (Fill and everything built on it), for EngineStats::prg_bytes.
  uint64_t bytes_drawn() const;

 private:
  Prg(const Seed& key, PrfKind kind);
  void Refill();

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A PRF from a 16-byte key. Each counter gives 32 bytes (an element of any field:
// FromUniform256) or 16 (an element of GF(2^127 - 1), where 2^128 mod p = 2 makes 16 bytes
// 2^-127-close to uniform; or an integer of ExpandIntegers). ExpandElements(counter, n) gives
// element i from counter + i, so Expand(c, 2)[1] == Expand(c + 1, 1)[0], and calls on
// disjoint counter ranges never share keystream.
//   AES-128: counter c owns blocks 2c and 2c + 1 (the CTR keystream of those blocks); 16-byte
//     outputs are block 2c alone.
//   ChaCha20 (key as in PrfKind): the 32-byte outputs are bytes [32c, 32c + 32) of one
//     ChaCha20 stream, the 16-byte ones bytes [16c, 16c + 16) of another; stream position p
//     is block b = p / 64 with the 16-byte IV of EVP_chacha20 = LE32(b mod 2^32),
//     LE32(b / 2^32), LE32(output width), LE32(0): the 64-bit block index is the counter word
//     and the first nonce word, and the width separates the two streams.
// output_bytes() counts the keystream bytes handed out (EngineStats::prf_bytes).
// Thread-compatible (const methods are safe to call concurrently).
class Prf {
 public:
  explicit Prf(const Prg::Seed& key, PrfKind kind = PrfKind::kAes128);
  Prf(Prf&&) noexcept;
  Prf& operator=(Prf&&) noexcept;
  ~Prf();
  void ExpandElements(const Field& f, uint64_t counter, size_t n, Fp* out) const;
  // n uniform integers in [0, 2^bits), 1 <= bits <= 127 (16 bytes each, little-endian).
  void ExpandIntegers(uint64_t counter, size_t n, int bits, u128* out) const;

  PrfKind kind() const;
  // Keystream bytes the expansions have used so far: 16 or 32 per output, as above.
  uint64_t output_bytes() const;

 private:
  // The first `stride` bytes (16 or 32) of the blocks of counters counter .. counter + n - 1,
  // handed to `sink` a chunk at a time as (index of the chunk's first element, elements in it,
  // their bytes).
  void Expand(uint64_t counter, size_t n, size_t stride,
              const std::function<void(size_t, size_t, const uint8_t*)>& sink) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Wipe memory that held secrets (keys, seeds); not optimised away (OPENSSL_cleanse).
void SecureWipe(void* p, size_t n);
template <typename T>
void SecureWipe(std::vector<T>& v) {
  if (!v.empty()) SecureWipe(v.data(), v.size() * sizeof(T));
}
template <typename T>
void SecureWipe(std::vector<std::vector<T>>& vv) {
  for (auto& v : vv) SecureWipe(v);
}

// Wipes the vectors it was given when it goes out of scope, on every exit of a function that
// holds a row or its shares (early returns of PA_ASSIGN_OR_RETURN included).
template <typename... V>
class WipeOnExit {
 public:
  explicit WipeOnExit(V&... v) : v_(v...) {}
  ~WipeOnExit() {
    std::apply([](auto&... v) { (SecureWipe(v), ...); }, v_);
  }
  WipeOnExit(const WipeOnExit&) = delete;
  WipeOnExit& operator=(const WipeOnExit&) = delete;

 private:
  std::tuple<V&...> v_;
};

}  // namespace privauction
