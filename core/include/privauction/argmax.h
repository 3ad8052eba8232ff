// Argmax / argmin with the top two values, over many shared vectors at once, as tournament
// trees: each level compares neighbouring nodes of every vector in one batched comparison and
// merges them with one or two batched multiplication rounds. Ties go to the lowest index.
//
// Result per vector: the best value, the second best (the best of the others; a vector of length
// 1 gets the sentinel -2^(ell-1) for max, 2^(ell-1) - 1 for min), the one-hot position of the
// best, and its index as a shared integer. Nothing is opened except the statistically masked
// values inside comparisons. Rounds: 2 to prepare all masks, then per level
// (1 + ceil(log2 ell)) comparison rounds + 1 (the first level) or + 2 (later levels).
#pragma once

#include <vector>

#include "privauction/comparison.h"
#include "privauction/engine.h"
#include "privauction/preprocessing.h"

namespace privauction {

struct ArgBest {
  Fp best;
  Fp second;
  Shares onehot;  // one share per position; exactly one position holds 1
  Fp index;       // sum_j j * onehot[j]
};

enum class Extremum { kMax, kMin };

// Every vector must be nonempty with values in the signed ell-bit range.
Result<std::vector<ArgBest>> ArgBestTopTwo(Engine& e, const std::vector<Shares>& vectors,
                                           Extremum kind, const ComparisonParams& params);

// The tournament with masks from `masks` (shape PrepareLtzMasks(diff_bits)), for callers that
// preprocess for many steps at once: `diff_bits` is the bit length of the differences compared,
// `sentinel` the runner-up of a vector of length 1. With need_second false the runner-up is not
// tracked (`second` is meaningless) and a merge of inner nodes costs one comparison and one
// multiplication round instead of three and two. `extra_ltz` values (differences of diff_bits
// bits) ride along in the first level's comparison batch; their [x < 0] land in *extra_out.
// Comparisons: TournamentComparisons(lengths, need_second).
Result<std::vector<ArgBest>> TournamentTopTwo(Engine& e, const std::vector<Shares>& vectors,
                                              Extremum kind, int diff_bits, Fp sentinel,
                                              MaskPool& masks, bool need_second,
                                              const Shares& extra_ltz = {},
                                              Shares* extra_out = nullptr);
// Per vector of length L: sum over levels of floor(w / 2) merges (w = L, ceil(L / 2), ...),
// one comparison each at the first level or without need_second, three at later levels.
size_t TournamentComparisons(const std::vector<size_t>& lengths, bool need_second);

// The all-pairs alternative, for fewer rounds at more traffic: for every vector, all
// L (L - 1) / 2 pairwise comparisons in one batched LessThanZero (with masks from `masks`,
// shape PrepareLtzMasks(ell + 1)), then ranks W_j = the number of positions j beats, where on
// ties the lower index beats the higher; the ranks of a vector are distinct, in [0, L - 1].
// The best is the position of rank L - 1 and the runner-up that of rank L - 2 (one round of
// small-range evaluation, see small_range.h). `extra_ltz` values (differences of the same bit
// length) ride along in the same comparison batch; their [x < 0] land in *extra_out.
// Rounds: 1 + ceil(log2 ell) (online; masks preprocessed).
Result<std::vector<Shares>> PairwiseRanks(Engine& e, const std::vector<Shares>& vectors,
                                          Extremum kind, int diff_bits, MaskPool& masks,
                                          const Shares& extra_ltz = {}, Shares* extra_out = nullptr);
// The number of LessThanZero masks PairwiseRanks needs.
size_t PairwiseComparisons(const std::vector<size_t>& lengths);

}  // namespace privauction
