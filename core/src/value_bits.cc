#include "privauction/value_bits.h"

#include <string>

#include "privauction/argmax.h"
#include "privauction/comparison.h"

namespace privauction {

Result<int> DeriveValueBits(Engine& e, const Shares& values, int ceiling, int kappa) {
  if (values.empty()) return Status::InvalidArgument("DeriveValueBits: no values");
  if (ceiling < 2 || ceiling > 62) {
    return Status::InvalidArgument("DeriveValueBits: ceiling must be in [2, 62], got " +
                                   std::to_string(ceiling));
  }
  if (ceiling == 2) return 2;  // nothing to learn
  const Field& f = e.field();
  // Differences of two ceiling-bit values, and max - 2^(k-1) for k < ceiling, have ceiling + 1
  // bits.
  const int bits = ceiling + 1;
  const size_t tests = static_cast<size_t>(ceiling - 2);
  Shares negated(values.size());
  for (size_t k = 0; k < values.size(); ++k) negated[k] = f.Neg(values[k]);
  const std::vector<Shares> vectors = {values, negated};
  const size_t count =
      TournamentComparisons({values.size(), values.size()}, false) + 2 * tests;
  PA_ASSIGN_OR_RETURN(MaskBatch batch, PrepareLtzMasks(e, count, bits, kappa));
  MaskPool masks(std::move(batch));
  PA_ASSIGN_OR_RETURN(std::vector<ArgBest> top,
                      TournamentTopTwo(e, vectors, Extremum::kMax, bits, f.Zero(), masks, false));
  const Fp max = top[0].best, neg_min = top[1].best;
  // [max < 2^(k-1)] and [-min < 2^(k-1) + 1], k = 2 .. ceiling - 1.
  Shares diffs(2 * tests);
  for (size_t i = 0; i < tests; ++i) {
    const Fp bound = f.PowerOfTwo(static_cast<int>(i) + 1);  // 2^(k-1), k = i + 2
    diffs[i] = f.Sub(max, bound);
    diffs[tests + i] = f.Sub(f.Sub(neg_min, bound), f.One());
  }
  PA_ASSIGN_OR_RETURN(Shares lt, LessThanZero(e, diffs, bits, masks));
  PA_ASSIGN_OR_RETURN(Shares fit, e.Mul(Shares(lt.begin(), lt.begin() + tests),
                                        Shares(lt.begin() + tests, lt.end())));
  Fp sum = f.Zero();
  for (const Fp& x : fit) sum = f.Add(sum, x);
  PA_ASSIGN_OR_RETURN(std::vector<Fp> opened, e.Open({sum}, "value_bits"));
  const i128 fitting = f.ToSigned(opened[0]);
  if (fitting < 0 || fitting > static_cast<i128>(tests)) {
    return Status::Internal("DeriveValueBits: the opened count is out of range");
  }
  return ceiling - static_cast<int>(fitting);
}

}  // namespace privauction
