#include "privauction/value_bits.h"

#include <algorithm>
#include <string>

#include "privauction/argmax.h"
#include "privauction/comparison.h"

namespace privauction {

int64_t RowExtent(const std::vector<int64_t>& row) {
  int64_t extent = 0;
  for (const int64_t x : row) extent = std::max(extent, x >= 0 ? x : -(x + 1));
  return extent;
}

Result<int> DeriveValueBits(Engine& e, const Shares& extents, int ceiling, int kappa) {
  if (extents.empty()) return Status::InvalidArgument("DeriveValueBits: no extents");
  if (ceiling < 2 || ceiling > 62) {
    return Status::InvalidArgument("DeriveValueBits: ceiling must be in [2, 62], got " +
                                   std::to_string(ceiling));
  }
  if (ceiling == 2) return 2;  // nothing to learn
  const Field& f = e.field();
  // Extents are in [0, 2^(ceiling-1)): their differences, and max - 2^(k-1) for k < ceiling,
  // are in (-2^(ceiling-1), 2^(ceiling-1)): ceiling bits.
  const int bits = ceiling;
  const size_t tests = static_cast<size_t>(ceiling - 2);
  const size_t count = TournamentComparisons({extents.size()}, false) + tests;
  PA_ASSIGN_OR_RETURN(MaskBatch batch, PrepareLtzMasks(e, count, bits, kappa));
  MaskPool masks(std::move(batch));
  PA_ASSIGN_OR_RETURN(std::vector<ArgBest> top,
                      TournamentTopTwo(e, {extents}, Extremum::kMax, bits, f.Zero(), masks, false));
  const Fp max = top[0].best;
  Shares diffs(tests);  // [max - 2^(k-1) < 0], k = 2 .. ceiling - 1
  for (size_t i = 0; i < tests; ++i) diffs[i] = f.Sub(max, f.PowerOfTwo(static_cast<int>(i) + 1));
  PA_ASSIGN_OR_RETURN(Shares fit, LessThanZero(e, diffs, bits, masks));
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
