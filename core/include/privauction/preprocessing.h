// Input-independent preprocessing: random masks for comparisons and powers of random elements
// for small-range function evaluation, made in one batch whose multiplications and openings
// share rounds.
//
// Semi-honest, t < N/2. The only openings are u = r^2 of uniformly random r (square trick for
// random bits): u is a uniform nonzero square whatever bit is produced, so it is not a reveal.
#pragma once

#include <cstddef>
#include <vector>

#include "privauction/engine.h"

namespace privauction {

// Random masks for `count` masked openings: each has `low_bits` shared random bits
// r_0..r_{low-1} and a shared integer r = sum_i 2^i r_i + 2^low * r'', where r'' is a random
// integer (Engine::RandomIntegers) that is uniform on a window of 2^high_bits values to any t
// parties. With PRSS the r'' cost no communication.
struct MaskBatch {
  int low_bits = 0;
  int high_bits = 0;
  size_t count = 0;
  Shares bits;   // count * low_bits, instance-major
  Shares low;    // sum_i 2^i r_i
  Shares full;   // low + 2^low_bits * r''
};

// p must exceed every value opened with such a mask (value_bits bits, masked by full):
// 2^(value_bits + high_bits + slack + 1), slack = Engine::RandomIntegerSlackBits().
Status CheckMaskBound(const Engine& e, int value_bits, int high_bits);

// [rho^1], ..., [rho^degree] for `count` independent uniformly random rho (instance-major).
struct PowerTuples {
  int degree = 0;
  size_t count = 0;
  Shares powers;
};

struct MaskShape {
  size_t count = 0;
  int low_bits = 0;
  int high_bits = 0;
};
struct PowerShape {
  size_t count = 0;
  int degree = 0;
};

struct Preprocessed {
  std::vector<MaskBatch> masks;     // one per MaskShape, in order
  std::vector<PowerTuples> powers;  // one per PowerShape, in order
};

// How the square trick opens u = r^2. kReduced: [r^2] = Mul(r, r) (a degree reduction), then
// a masked opening: two rounds, two elements per bit. kDirect: the local squares r_i^2 are
// opened from all N shares, re-randomised by a pairwise zero sharing of degree N - 1
// (Engine::FusedRound): one round, one element per bit, with either relay and randomness.
enum class SquareOpening { kReduced, kDirect };

// Everything in one batch. Rounds: max(2, ceil(log2 max_degree)) with PRSS and kReduced,
// max(1, ceil(log2 max_degree)) with kDirect (one more with interactive randomness); a rare
// (probability ~1/p per bit) redo adds 2. Rounds are engine rounds of the engine's relay
// (a king round counts two).
Result<Preprocessed> Preprocess(Engine& e, const std::vector<MaskShape>& masks,
                                const std::vector<PowerShape>& powers,
                                SquareOpening squares = SquareOpening::kReduced);

// The square trick's last step: b = (r * u^((p-3)/4) + 1) / 2 for the opened nonzero square
// u = r^2 (r * u^((p-3)/4) = +-1, each with probability 1/2; needs p = 3 mod 4).
Fp BitFromSquare(const Field& f, Fp r, Fp u);
// Replaces bits[k] for every k in `todo` (those whose square opened as 0, probability 1/p) with
// fresh random bits, repeating until no square is 0. Two rounds per attempt (three with
// interactive randomness); none if `todo` is empty.
Status RedoZeroSquares(Engine& e, std::vector<size_t> todo, Shares* bits);

// A pool consumed front to back (preprocessed material is never reused).
template <typename Batch>
class Pool {
 public:
  Pool() = default;
  explicit Pool(Batch batch) : batch_(std::move(batch)) {}
  size_t remaining() const { return batch_.count - next_; }
  const Batch& batch() const { return batch_; }
  // Index of the first of `k` fresh items; false if not enough are left.
  bool Take(size_t k, size_t* first) {
    if (remaining() < k) return false;
    *first = next_;
    next_ += k;
    return true;
  }

 private:
  Batch batch_;
  size_t next_ = 0;
};

using MaskPool = Pool<MaskBatch>;
using PowerPool = Pool<PowerTuples>;

}  // namespace privauction
