// Functions of small-range shared values in one round (Bar-Ilan and Beaver's unbounded fan-in
// technique): for x in {0, ..., D} and any public table f(0..D), open c = x + rho for a uniformly
// random rho whose powers [rho^1..rho^D] were preprocessed; then
//   f(x) = f(c - rho) = sum_l g_l(c) [rho^l]
// with g_l the coefficients of the Taylor shift of f's interpolating polynomial: linear in the
// preprocessed powers, so local. c is uniform in GF(p) whatever x is: not a reveal.
// Semi-honest, t < N/2. A value outside {0..D} gives a meaningless result (callers guarantee
// the range, e.g. ranks and counts).
#pragma once

#include <vector>

#include "privauction/engine.h"
#include "privauction/preprocessing.h"

namespace privauction {

class SmallRangeEval {
 public:
  // Takes x.size() power tuples from `pool` (degree D = pool.batch().degree).
  static Result<SmallRangeEval> Begin(const Field& f, const Shares& x, PowerPool& pool);
  // The values to open with OpenMasked (or inside a fused round).
  const Shares& masked() const { return masked_; }
  // [f(x_k)] for every table (each of size D + 1: f(0), ..., f(D); EvalSmallRange refuses
  // other sizes with Internal); result[table][k].
  std::vector<Shares> Finish(const std::vector<Fp>& opened,
                             const std::vector<std::vector<Fp>>& tables) const;

 private:
  SmallRangeEval(const Field& f, int degree) : field_(f), degree_(degree) {}
  Field field_;
  int degree_;
  Shares masked_;
  std::vector<const Fp*> powers_;  // per value: rho^1..rho^D inside the pool's batch
};

// Begin, OpenMasked, Finish: one round.
Result<std::vector<Shares>> EvalSmallRange(Engine& e, const Shares& x, PowerPool& pool,
                                           const std::vector<std::vector<Fp>>& tables);

// The table of [x == k] over {0..degree}.
std::vector<Fp> IndicatorTable(const Field& f, int degree, int k);

}  // namespace privauction
