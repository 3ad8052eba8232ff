// Determinants of secret-shared matrices and the Schwartz-Zippel match test (doc/auction.md,
// "schwartz-zippel match test"; the paper's Protocol 3), plus the two zero tests its callers
// need: an opened match bit (OpenIsNonzero) and a shared one for fixed-iteration mode
// (IsNonzeroShared).
//
// Threat model: semi-honest (passive) corruption of t < N/2 parties, as the Engine. Nothing
// opened by SecureDeterminants, SecureScaledDeterminants, SchwartzZippelCombined or
// IsNonzeroShared depends on the secrets; all their openings are OpenMasked (not reveals):
//   - lambda_q: uniformly random field elements, independent of the input;
//   - M_q = R_q (X - lambda_q I) for a fresh random R_q = L_q U_q (L_q unit lower triangular,
//     U_q upper triangular with random nonzero diagonal). R_q is uniform on the matrices whose
//     leading principal minors are all nonzero (all but a fraction <= M/p of GL_M), so whenever
//     X - lambda_q I is invertible M_q is within statistical distance ~M/p of uniform on GL_M,
//     whatever X is -- in particular whatever the rank of X. A masked singular X is never opened:
//     det X is interpolated at 0 from det(X - lambda_q I) at random points;
//   - e_i = d_i * w_i for the diagonal d_i of U_q and a random w_i: uniform nonzero, independent
//     of d_i, so det R_q = prod d_i stays uniformly random and hides det(X - lambda_q I);
//   - u = r^2 for uniformly random r (square trick for random bits): a uniform nonzero square,
//     independent of the bit produced;
//   - IsNonzeroShared: c = x + r with r uniform on [0, 2^bits(p)) from random bits (hides x up to
//     statistical distance (2^bits(p) - p) / 2^bits(p), 2^-127 for p = 2^127 - 1), and
//     d = h + r' with a (7 + kappa)-bit statistical mask (see IsNonzeroShared).
// OpenIsNonzero is the one reveal here: it opens x_k * r_k under the caller's label.
//
// Malicious mode (Security::kMalicious, engine_verify.cc): every product here is made with
// ProductSums (the entries of U_q, of R_q and of A are left factors shared by several terms,
// their MACs reduced once each), so Verify covers them like any other product, and every
// opening is checked against all N shares after the products before it (Engine::CheckedRound).
// An additive error in R_q, X or a tree is caught before a value it touches is opened; the
// reveal of OpenIsNonzero runs Verify first.
//
// Failure: the rare events that make a step unusable (lambda_q an eigenvalue of X, probability
// <= M/p per point; a zero diagonal entry or helper, probability 2M/p per point; two equal
// lambdas, probability ~M^2/p) are detected on public values, identically on every party, and
// end the call with Status::Internal. They depend only on the random choices (and, for the
// eigenvalue case, on X only with probability <= M/p), so the failure path leaks nothing but
// that negligible-probability event; there is no silent retry. A zero square in the square
// trick (probability 1/p per bit) is redone with fresh randomness (input-independent).
//
// Rounds, as implemented, with PRSS randomness (interactive randomness adds one round for the
// single Random call each function makes); any batch size costs the same:
//   SecureDeterminants, M x M:        M <= 1: 0;  M >= 2: max(3, ceil(log2 M))
//   SecureScaledDeterminants:         M = 0: 0;   M = 1: 1 (a Mul);
//                                     M >= 2: max(3, ceil(log2(M + 1)))
//   SchwartzZippelCombined(Batch):    W = M + (trials > 1 ? 1 : 0);
//                                     full entries: max(3, ceil(log2 W));
//                                     small entries: max(4, ceil(log2 W))
//   OpenIsNonzero:                    2
//   IsNonzeroShared:                  4 + ceil(log2 m), m = bit length of bits(p)
//                                     (7 for p = 2^127 - 1 and for p = 2^61 - 1)
// (3 for the determinant = reshare of R_q = L_q U_q, reshare of M_q, one opening; the product
// tree over prod_i d_i^-1 runs in the same rounds and only adds rounds beyond depth 3; small SZ
// entries add the opening of the square trick.) DeterminantRounds and friends return these.
// The (probability ~count/p) redo of a zero square adds 3 rounds to small-entry SZ and 2 to
// IsNonzeroShared (one more each with interactive randomness).
#pragma once

#include <cstddef>
#include <string_view>
#include <vector>

#include "privauction/engine.h"
#include "privauction/field.h"

namespace privauction {

// An M x M matrix of shares, as rows.
using ShareMatrix = std::vector<Shares>;

// [det matrices[b]] for every b. All matrices must be square of one common size M (InvalidArgument
// otherwise); M = 0 gives 1. Method: det(X - lambda I) = (-lambda)^M + g(lambda) with deg g < M,
// so det X = g(0) is interpolated from M random points lambda_q; each det(X - lambda_q I) is
// det(M_q) / det(R_q) with M_q opened (see the header comment).
Result<Shares> SecureDeterminants(Engine& e, const std::vector<ShareMatrix>& matrices);

// [scales[b] * det matrices[b]], with the multiplication by the shared scale folded into the
// determinant's product tree (no extra round unless the tree gets deeper).
Result<Shares> SecureScaledDeterminants(Engine& e, const std::vector<ShareMatrix>& matrices,
                                        const Shares& scales);

// The bits [x_k != 0], revealed to every party under `label` (one reveal record, count =
// x.size()): opens x_k * r_k for random [r_k], which is 0 iff x_k = 0 and otherwise uniform on
// the nonzero elements. Wrong (reports 0 for x_k != 0) only if r_k = 0, probability 1/p.
// Empty x: no rounds, no record.
Result<std::vector<bool>> OpenIsNonzero(Engine& e, const Shares& x, std::string_view label);

// Shares of the bits [x_k != 0] for arbitrary field elements x_k, opening only masks.
//   1. c = x + r, r = sum_{i < K} 2^i r_i from K = bits(p) random bits, is opened. r is uniform on
//      [0, 2^K), so c is within statistical distance (2^K - p) / 2^K of uniform (2^-127 for
//      p = 2^127 - 1). x = 0 iff c = r as integers, except if r >= p (same probability; then x = 0
//      is reported as nonzero).
//   2. The Hamming distance h = sum_i (c_i xor r_i) in [0, K] is linear in the shared bits; h = 0
//      iff x = 0. h + r' is opened, r' = sum_{i < m} 2^i r'_i + 2^m r'' with m = bit length of K
//      and r'' a random integer of kappa bits (statistical distance 2^-kappa), and
//      [h == 0] = prod_{i < m} (1 - (d_i xor r'_i)) over the low m bits d_i of the opening.
// `kappa` is the session's statistical security (AuctionParams::kappa; InvalidArgument outside
// [1, 100]). Needs p = 3 mod 4 (square trick), (2^K - p) / 2^K <= 2^-kappa (p close to a power
// of two, e.g. a Mersenne prime), and p > 2^(m + kappa + slack + 1); FailedPrecondition
// otherwise.
Result<Shares> IsNonzeroShared(Engine& e, const Shares& x, int kappa);

struct SzOptions {
  int trials = 1;                   // k >= 1 (at most 64)
  bool full_field_entries = false;  // x entries uniform in GF(p) (else small, in [1, 2^b])
};

// For an M x M assignment matrix A of shares whose rows are one-hot (0/1 with one 1 per row):
// shares of sum_l rho_l * det(X_l), l < trials, X_l[i][j] = A[i][j] * x_l[i][j] with fresh
// random shared entries x_l: `small`: uniform in [1, 2^b], 2^b >= 2M, as 1 + sum_i 2^i bit_i;
// `full`: uniform field elements (nonzero except with probability 1/p). rho_l are random shared
// field elements (rho_1 = 1 when trials = 1). The value is nonzero iff A is a permutation
// matrix, except with probability about 1/p: for one-hot rows, det X_l != 0 iff the columns
// are distinct, for any nonzero entries (for a general 0/1 A it is Edmonds' test, error
// <= M / 2^b per small trial). Open the bit with OpenIsNonzero, or keep it shared with
// IsNonzeroShared. All trials are one SecureScaledDeterminants-style batch.
Result<Fp> SchwartzZippelCombined(Engine& e, const ShareMatrix& a, const SzOptions& o);
// The same for many assignment matrices (all of one size) at the cost of one.
Result<Shares> SchwartzZippelCombinedBatch(Engine& e, const std::vector<ShareMatrix>& as,
                                           const SzOptions& o);

// The determinant of a public matrix by Gaussian elimination over the field.
Fp PublicDeterminant(const Field& f, std::vector<std::vector<Fp>> m);

// Round counts with PRSS randomness (see the header comment); add 1 for interactive randomness.
int DeterminantRounds(size_t m);
int ScaledDeterminantRounds(size_t m);
int SchwartzZippelRounds(size_t m, const SzOptions& o);
int IsNonzeroSharedRounds(const Field& f);

}  // namespace privauction
