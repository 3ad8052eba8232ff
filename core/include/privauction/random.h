// Cryptographic randomness for one party: a DRBG (AES-128-CTR, libcrypto) seeded from the
// system CSPRNG (OpenSSL RAND_bytes), or from a fixed seed for reproducible tests and the
// simulator. Not thread-safe: one Prg per party (per thread).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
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

// A PRF from a 16-byte key: AES-128 in counter mode over block indices. Expand(counter, n)
// returns n field elements, each from 32 bytes of output at blocks [2*(counter+i), 2*(counter+i)+1].
// Thread-compatible (const methods are safe to call concurrently).
class Prf {
 public:
  explicit Prf(const Prg::Seed& key);
  Prf(Prf&&) noexcept;
  Prf& operator=(Prf&&) noexcept;
  ~Prf();
  void ExpandElements(const Field& f, uint64_t counter, size_t n, Fp* out) const;
  // n uniform integers in [0, 2^bits), 1 <= bits <= 127, from the same block layout (the first
  // 16 bytes of each 32-byte slot, little-endian).
  void ExpandIntegers(uint64_t counter, size_t n, int bits, u128* out) const;

 private:
  void Expand(uint64_t counter, size_t n,
              const std::function<void(size_t, const uint8_t*)>& sink) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Wipe memory that held secrets (keys, seeds); not optimised away (OPENSSL_cleanse).
void SecureWipe(void* p, size_t n);

}  // namespace privauction
