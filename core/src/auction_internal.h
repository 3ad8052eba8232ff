// Internal to the secure auction (not installed): what auction.cc (input, output, set-up),
// auction_bertsekas.cc and auction_paper.cc (the two algorithms) share.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "privauction/auction.h"
#include "privauction/engine.h"
#include "privauction/preprocessing.h"

namespace privauction::internal {

using Matrix = std::vector<Shares>;  // rows of shares

// Preprocessed material for the iterations, refilled in batches of a growing number of
// iterations (1, 2, 4, ... capped by memory and by `iterations_left`), so the preprocessing
// rounds are amortised. A bertsekas auction whose length is not known in advance asks for one
// iteration at a time (Ensure(1)): nothing made is thrown away when it stops, for a few more
// rounds (at m = 10, 18 % fewer bytes and 4 % more rounds than doubling; doc/auction.md).
class PrepSupply {
 public:
  PrepSupply(Engine& e, SquareOpening squares, int diff_bits, int kappa, int degree,
             size_t ltz_per_iter, size_t powers_per_iter, size_t noise_per_iter = 0,
             int noise_bits = 0)
      : e_(e),
        squares_(squares),
        diff_bits_(diff_bits),
        kappa_(kappa),
        degree_(degree),
        ltz_per_iter_(ltz_per_iter),
        powers_per_iter_(powers_per_iter),
        noise_per_iter_(noise_bits > 0 ? noise_per_iter : 0),
        noise_bits_(noise_bits) {}

  // Makes sure one more iteration's material is there; `iterations_left` bounds a refill.
  Status Ensure(int iterations_left);
  MaskPool& ltz() { return ltz_; }
  PowerPool& powers() { return powers_; }
  // Fresh uniformly random noise_bits-bit integers (the `low` part of masks), for tie-breaking.
  Result<Shares> Noise(size_t count);

 private:
  Engine& e_;
  SquareOpening squares_;
  int diff_bits_, kappa_, degree_;
  size_t ltz_per_iter_, powers_per_iter_, noise_per_iter_;
  int noise_bits_;
  size_t next_batch_ = 1;
  MaskPool ltz_;
  MaskPool noise_;
  PowerPool powers_;
};

// The rows of `m` one after the other.
Shares Flatten(const Matrix& m);

// Shared state and public context of one auction run.
struct Ctx {
  Engine& e;
  const Field& f;
  const AuctionParams& p;
  int M;
  int diff_bits;
  // Valuations, M x M: bertsekas scaled by M (M + 1), paper in original units; the rectangular
  // auction R x C, scaled by R + 1.
  Matrix V;
  BertsekasTuning tuning;  // bertsekas: p.bertsekas resolved for the shape (no kAuto left)

  // Iteration `it` (1-based) has begun: AuctionParams::progress_iterations.
  void Began(int it) const {
    if (p.progress_iterations != nullptr) p.progress_iterations->store(it, std::memory_order_relaxed);
    e.SetPhase("iteration " + std::to_string(it));
    e.SetCostPhase("iterations");
  }
  // Iteration `it`'s material is being prepared (names the phase of integrity failures).
  void Preparing(int it) const {
    e.SetPhase("iteration " + std::to_string(it));
    e.SetCostPhase("preprocessing");
  }
};

// The maxima of a batch of vectors as one-hot positions (ties to the lowest index), the
// maximum values and (need_second) the runner-up values, by either method. `extra_ltz` values
// ride along in the comparison batch, their [x < 0] in *extra_out. All-pairs reads the one-hot
// positions from ranks and leaves the values empty (the caller forms them as inner products).
struct Maxima {
  Shares best_onehot;    // vector-major
  Shares second_onehot;  // all pairs with need_second only
  Shares best;           // tournament only
  Shares second;         // tournament with need_second only
  Shares sr_extra;       // sr_table at each of the caller's sr_inputs
};
// `sr_inputs` are small-range values to evaluate with `sr_table` in the same step (all pairs
// evaluates them with the ranks, in one round).
// All vectors have the same length; `degree` is the power-tuple degree of `prep` (all pairs reads
// ranks 0..length-1 with it). Defined in auction_bertsekas.cc.
Result<Maxima> FindMaxima(Engine& e, bool tournament, int degree, int diff_bits,
                          PrepSupply& prep, const std::vector<Shares>& vectors, bool need_second,
                          const Shares& extra_ltz = {}, Shares* extra_out = nullptr,
                          const Shares& sr_inputs = {}, const std::vector<Fp>& sr_table = {});

// The assignment A (one-hot, M x M) on shares; *iterations the number run. auction_bertsekas.cc.
Result<Matrix> RunBertsekas(Ctx& c, int* iterations);
// The rectangular auction of `rows` bidders for `cols` items (c.V is rows x cols, scaled by
// rows + 1): the owner matrix, rows x cols. auction_rectangular.cc.
Result<Matrix> RunRectangular(Ctx& c, int rows, int cols, int* iterations);
// The same for the paper's Protocol 2; with `revealed_noise`, every iteration's tie-breaking
// noise is opened into it (test hook). auction_paper.cc.
Result<Matrix> RunPaper(Ctx& c, int* iterations,
                        std::vector<std::vector<std::vector<int64_t>>>* revealed_noise);

}  // namespace privauction::internal
