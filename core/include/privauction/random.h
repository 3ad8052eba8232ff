// Cryptographic randomness for one party: a DRBG (AES-128-CTR, libcrypto) seeded from the
// system CSPRNG (OpenSSL RAND_bytes), or from a fixed seed for reproducible tests and the
// simulator. Not thread-safe: one Prg per party (per thread).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <tuple>
#include <vector>

#include "privauction/field.h"
#include "privauction/status.h"

namespace privauction {

class Prg {
 public:
  using Seed = std::array<uint8_t, 16>;

  // Seeded from RAND_bytes. Fails only if the system CSPRNG fails.
  static Result<Prg> FromSystem();
  // Deterministic stream for tests and simulation (seed expanded by SHA-256 with the label).
  static Prg FromSeed(uint64_t seed, uint64_t label = 0);
  static Prg FromKey(const Seed& key);

  Prg(Prg&&) noexcept;
  Prg& operator=(Prg&&) noexcept;
  ~Prg();

  void Fill(uint8_t* out, size_t n);
  uint64_t NextU64();
  // Uniform in [0, bound), bound > 0, without modulo bias.
  uint64_t Uniform(uint64_t bound);
  Fp RandomElement(const Field& f);
  Seed NextKey();  // 16 fresh bytes, e.g. a PRSS subset key

 private:
  explicit Prg(const Seed& key);
  void Refill();

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A PRF from a 16-byte key: AES-128 of block indices (the CTR keystream of the blocks used).
// Counter c owns the two blocks 2c and 2c + 1. ExpandElements(counter, n) gives element i from
// the 32 bytes of counter + i (FromUniform256), except in GF(2^127 - 1), where the first
// 16 bytes suffice (2^128 mod p = 2: statistical distance 2^-127 from uniform) and only block
// 2 (counter + i) is computed. ExpandIntegers also takes the first block of each counter. So
// Expand(c, 2)[1] == Expand(c + 1, 1)[0], and calls on disjoint counter ranges never share
// keystream.
// Thread-compatible (const methods are safe to call concurrently).
class Prf {
 public:
  explicit Prf(const Prg::Seed& key);
  Prf(Prf&&) noexcept;
  Prf& operator=(Prf&&) noexcept;
  ~Prf();
  void ExpandElements(const Field& f, uint64_t counter, size_t n, Fp* out) const;
  // n uniform integers in [0, 2^bits), 1 <= bits <= 127 (16 bytes each, little-endian).
  void ExpandIntegers(uint64_t counter, size_t n, int bits, u128* out) const;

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
