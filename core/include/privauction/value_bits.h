// The bit length the valuations need, computed on shares: a range every robot can run the
// auction at without knowing the others' values (doc/threat-model.md, "The value range").
#pragma once

#include <cstdint>
#include <vector>

#include "privauction/engine.h"
#include "privauction/status.h"

namespace privauction {

// A robot's own row, in plaintext: max over its values x of (x >= 0 ? x : -x - 1), 0 for an
// empty row. A row fits ell bits ([-2^(ell-1), 2^(ell-1))) exactly when its extent is below
// 2^(ell-1). The robot deals it with its row when the range is derived.
int64_t RowExtent(const std::vector<int64_t>& row);

// The least ell in [2, ceiling] with every shared extent below 2^(ell-1), for extents in
// [0, 2^(ceiling-1)) (rows checked against the ceiling at input). Opens exactly one value, ell
// (reveal label "value_bits"); the extents and their maximum stay shared. Protocol: the maximum
// of the extents by one tournament (count - 1 comparisons of ceiling bits), then for
// k = 2 .. ceiling - 1 the tests [max < 2^(k-1)] (one batch) and the opening of their sum,
// which is ceiling - ell (the test is 1 exactly for k >= ell). Every party returns the same ell.
// Semi-honest: it trusts each robot's extent to be its row's (a robot that dealt a smaller one
// would take its own values out of the range the comparisons are sized for). InvalidArgument
// for no extents or a ceiling outside [2, 62].
Result<int> DeriveValueBits(Engine& e, const Shares& extents, int ceiling, int kappa);

}  // namespace privauction
