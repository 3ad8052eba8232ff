// Random bits, comparison and equality on shares, after Catrina and de Hoogh, "Improved
// Primitives for Secure Multiparty Integer Computation" (SCN 2010), with statistical masking.
//
// Values are signed integers of a public bit length; inputs outside it give wrong results (the
// callers check ranges before sharing). A comparison opens one value c = x + r, where r is a
// random integer of (bits + kappa) bits made of shared random bits: c reveals nothing about x
// except with probability about 2^-kappa, so the opening is not a reveal. Needs
// p > 2^(ell + kappa + 2) and p = 3 mod 4 (Field::CheckComparisonParams).
//
// Rounds: preparing masks costs 2 rounds for any batch (PrepareMasks). Online, LessThan of
// ell-bit values costs 1 + ceil(log2 ell) rounds (one masked opening, then a carry tree over the
// ell low bits of the (ell + 1)-bit difference), EqualZero of L-bit values 1 + ceil(log2 L).
// All batched: a vector of any length costs the rounds of one element.
#pragma once

#include <cstddef>
#include <vector>

#include "privauction/engine.h"
#include "privauction/preprocessing.h"

namespace privauction {

struct ComparisonParams {
  int ell = 32;    // bit length of the signed inputs: values in [-2^(ell-1), 2^(ell-1))
  int kappa = 40;  // statistical security parameter of the masked openings
};

Status CheckComparisonParams(const Field& f, const ComparisonParams& params);

// Shares of `count` uniformly random bits by the square trick: [r] random, open r^2, and
// b = (r * (r^2)^(-1/2) + 1) / 2. Two rounds for any count.
Result<Shares> RandomBits(Engine& e, size_t count);

// Masks for `count` masked openings with `low_bits` random bits and a random integer of
// `high_bits` bits above them (see MaskBatch in preprocessing.h).
Result<MaskBatch> PrepareMasks(Engine& e, size_t count, int low_bits, int high_bits);

// CheckMaskBound (the field bound of a masked opening) is the preprocessing's
// (preprocessing.h).

// Masks for `count` LessThanZero calls on values of `bits` bits (shape low = bits - 1,
// high = kappa + 1).
Result<MaskBatch> PrepareLtzMasks(Engine& e, size_t count, int bits, int kappa);
// [x < 0] for signed values of `bits` bits (x in [-2^(bits-1), 2^(bits-1))), using masks from
// the pool (shape PrepareLtzMasks(bits)). 1 + ceil(log2(bits - 1)) rounds.
Result<Shares> LessThanZero(Engine& e, const Shares& x, int bits, MaskPool& masks);

// [a < b] for signed ell-bit a, b: LessThanZero(a - b) on ell + 1 bits. With masks prepared
// inside: 2 + 1 + ceil(log2 ell) rounds.
Result<Shares> LessThan(Engine& e, const Shares& a, const Shares& b, const ComparisonParams& p);

// [x == 0] for signed values of `bits` bits. With masks prepared inside: 2 + 1 + ceil(log2 bits)
// rounds.
Result<Shares> EqualZero(Engine& e, const Shares& x, int bits, int kappa);
// [a == b] for signed ell-bit a, b (EqualZero of the ell + 1 bit difference).
Result<Shares> Equal(Engine& e, const Shares& a, const Shares& b, const ComparisonParams& p);

// [c < r] for public m-bit integers c[k] and shared bits r (instance-major, m per instance):
// a carry-lookahead tree of depth ceil(log2 m), one batched round per level.
Result<Shares> BitLessThanPublic(Engine& e, const std::vector<u128>& c, const Shares& rbits,
                                 int m);

// Product of `width` shared values per instance (instance-major), a tree of depth
// ceil(log2 width), one batched round per level.
Result<Shares> ProductTree(Engine& e, Shares values, size_t width);

}  // namespace privauction
