// The bit length the valuations need, computed on shares: a range every robot can run the
// auction at without knowing the others' values (doc/threat-model.md, "The value range").
#pragma once

#include <vector>

#include "privauction/engine.h"
#include "privauction/status.h"

namespace privauction {

// The least ell in [2, ceiling] with every shared value in [-2^(ell-1), 2^(ell-1)), for values
// known to lie in the ceiling's range (checked at input). Opens exactly one value, ell (reveal
// label "value_bits"); the maximum and minimum it is derived from stay shared. Protocol: the
// maximum of the values and of their negations by one tournament (2 (nm - 1) comparisons of
// ceiling + 1 bits), then for k = 2 .. ceiling - 1 the tests [max < 2^(k-1)] and
// [-min <= 2^(k-1)], their products fit_k (one round) and the opening of sum_k fit_k = ceiling -
// ell (fit_k is 1 exactly for k >= ell). Every party returns the same ell. InvalidArgument for
// an empty input or a ceiling outside [2, 62].
Result<int> DeriveValueBits(Engine& e, const Shares& values, int ceiling, int kappa);

}  // namespace privauction
