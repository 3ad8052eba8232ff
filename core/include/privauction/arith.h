// Linear operations on shares (local, no communication) and the one-round products built on
// Engine::Mul / Engine::Reshare: oblivious select and inner products.
//
// A public constant enters a Shamir sharing as the constant polynomial: c - [a] subtracts every
// share from c (PublicMinus). Secure against t < N/2 passive corruptions like the Engine they
// run on.
#pragma once

#include <vector>

#include "privauction/engine.h"
#include "privauction/field.h"

namespace privauction {

// AddShares is the engine's (engine.h).
Shares SubShares(const Field& f, const Shares& a, const Shares& b);
// c - a for a public c (e.g. 1 - [bit]).
Shares PublicMinus(const Field& f, Fp c, const Shares& a);

// [cond ? x : y] = [cond] * ([x] - [y]) + [y], for bit-valued cond. One round.
Result<Shares> Select(Engine& e, const Shares& cond, const Shares& x, const Shares& y);

// [sum_k a[i][k] * b[i][k]] for every i: local products summed, then one reshare per inner
// product. One round, whatever the lengths.
Result<Shares> InnerProducts(Engine& e, const std::vector<Shares>& a, const std::vector<Shares>& b);

}  // namespace privauction
