// Plaintext reference implementations of the two auction algorithms of doc/auction.md.
//
// They make exactly the decisions of the MPC implementation, in the same order (same argmax tie
// rule, same bid-winner tie rule, same phase structure, same iteration count), so that tests can
// compare the secure run iteration for iteration. They run on plain values and are meant for
// tests, the simulator and parameter studies, never on real secret inputs in production.
//
// All internal arithmetic is on 128-bit integers: scaled values v*M*(M+1) and keys v*2^r exceed
// 64 bits for ell_in close to 62.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "privauction/status.h"
#include "privauction/uint128.h"

namespace privauction {

// Parameters of the bertsekas epsilon schedule. The defaults were chosen by tools/schedule_study.cc
// (ride-share and uniform instances, m = n = 3..20, with a tight ell_in): see auction_plain.cc.
// The schedule starts at 2^ell_in / start_divisor original units whatever the actual values, so
// an ell_in much larger than the values need costs extra iterations.
struct EpsilonScheduleParams {
  static constexpr int64_t kAuto = 0;
  // eps_1 = ceil(2^ell_in * (M+1) / start_divisor); >= 1, or kAuto: kForwardStartDivisor when
  // the resolved tuning runs forward iterations only (reverse_after == 0), else
  // kReverseStartDivisor.
  int64_t start_divisor = kAuto;
  int64_t theta = 10;  // eps_{k+1} = max(1, floor(eps_k / theta)); must be >= 2
};

// The auto start divisors (auction_plain.cc, "Choice of the defaults", says how they were
// measured). Forward iterations alone do best with a smaller first epsilon.
inline constexpr int64_t kForwardStartDivisor = 512;
inline constexpr int64_t kReverseStartDivisor = 128;

// What the bertsekas auction adds to the plain forward Jacobi auction with epsilon scaling
// (doc/auction.md); the defaults were chosen by measurement (auction_plain.cc). None of them
// changes the result, an exact optimum; they cut the iterations. kAuto picks by the public
// shape (ResolveTuning).
// Square auctions from this size on turn to reverse iterations when stuck (BertsekasTuning).
inline constexpr int kSquareReverseFromM = 12;

// n x m with |n - m| = 1 and 6 <= max(n, m) < kSquareReverseFromM: auto pads it to the square
// and runs forward iterations only instead of the rectangular auction, about half the cost
// (ride-share 9 x 10: 17.1 against 39.0 iterations; doc/auction.md, "Near-square shapes").
bool NearSquareShape(int n, int m);

struct BertsekasTuning {
  static constexpr int kAuto = -1;
  bool mean_start = true;  // start prices: the column means of the scaled values
  // Then [0, 8] sweeps: profits = row maxima of V - p, prices = column runners-up of
  // V - profits. Auto: 2 when M >= 5, else 0 (a sweep costs about as many rounds as an
  // iteration and saves less than one below M = 5).
  int start_sweeps = kAuto;
  // A phase switches to reverse iterations (unowned tasks bid for robots) after this many
  // forward iterations in a row without a new assignment, and back to forward after the next
  // new assignment; [0, 64], 0 = forward iterations only. Auto: 12 when n != m and not
  // NearSquareShape (padding makes identical dummy robots or tasks, and long price wars) or
  // M >= kSquareReverseFromM, else 0.
  // The reverse half doubles an iteration's comparisons and traffic, and below that size it
  // saves almost no iterations (ride-share 10 x 10: mean 22.4 against 23.2), so there it doubles
  // the auction's bytes; from M = 12 on, forward iterations alone have a long tail (doc/auction.md).
  int reverse_after = kAuto;
  // Shapes with n != m: 1 runs the rectangular auction (the smaller side bids for the larger
  // side's items by one forward phase from equal prices, on the n x m matrix: no padding, no
  // dummy bidders, no epsilon schedule; auction_plain.cc, RectangularRun, says why it is exact),
  // 0 pads to M x M as for a square auction. Auto: 1 when n != m, except near-square shapes
  // (NearSquareShape). Square shapes ignore it. With 1 the other fields are ignored (resolved to
  // no mean start, no sweeps, no reverse).
  int rectangular = kAuto;
};

// InvalidArgument unless start_sweeps is kAuto or in [0, 8] and reverse_after kAuto or in
// [0, 64].
Status ValidateBertsekasTuning(const BertsekasTuning& t);

// `t` with every kAuto replaced by its value for n robots and m tasks (M = max(n, m)).
BertsekasTuning ResolveTuning(const BertsekasTuning& t, int n, int m);

// "mean_start=1,start_sweeps=2,reverse_after=12,rectangular=0": how a session proposal names a
// resolved tuning.
std::string BertsekasTuningText(const BertsekasTuning& t);

// Headroom of BertsekasCompareBits over the scaled value range: with reverse iterations, and
// with forward iterations only.
inline constexpr int kBertsekasHeadroomBits = 6;
inline constexpr int kBertsekasForwardHeadroomBits = 3;

// Bit length of the differences the bertsekas auction compares, for values of ell_in bits, M x M
// after padding, and a largest epsilon eps_max (units of 1/(M+1)):
//   max(ell_in + ceil(log2(M (M+1))), ceil(log2(eps_max)) + ceil(log2(M)) + ceil(log2(M+1)))
//   + kBertsekasHeadroomBits, or + kBertsekasForwardHeadroomBits for forward iterations only.
// With reverse iterations every compared quantity (utilities, bids, offers, prices, profits)
// must stay below 2^(bits - 2) in magnitude; forward only, every compared difference stays below
// 2^(bits - 1) (proof at BertsekasRun in auction_plain.cc). The plaintext reference checks this
// and fails with Internal otherwise.
int BertsekasCompareBits(int ell_in, int M, int64_t eps_max, bool forward_only);

// Bit length of the differences the rectangular auction compares (R = min(n, m) bidders, values
// of ell_in bits scaled by R + 1): ell_in + ceil(log2(R + 1)) + 3. Every compared difference is
// below 3 * 2^ell_in (R + 1) + eps_max + 1 < 2^(bits - 1) in magnitude (proof at RectangularRun
// in auction_plain.cc; the plaintext reference checks each and fails with Internal otherwise).
int RectangularCompareBits(int ell_in, int R);

// The rectangular auction's quick phase (eps = 1 from equal prices) runs at most this many
// iterations; an auction still unfinished then goes on with epsilon scaling and the reverse
// clean-up (auction_plain.cc, RectangularRun). Public, like every iteration count.
inline constexpr int kRectangularQuickIterations = 8;
inline constexpr int64_t kRectangularStartDivisor = 256;
inline constexpr int64_t kRectangularTheta = 10;

// The rectangular auction's epsilon schedule after the quick phase, in units of 1/(R+1)
// original units: eps_1 = ceil(2^ell_in (R + 1) / kRectangularStartDivisor), then
// max(1, floor(eps / kRectangularTheta)) down to 1. Public: it depends only on ell_in and R.
std::vector<int64_t> RectangularSchedule(int ell_in, int R);

// What the clean-up adds to an unowned item's price when it looks for the least owned price
// lambda: W + eps_max + 1 (W = 2^ell_in (R + 1), eps_max = RectangularSchedule's first), more
// than any price spread, so an unowned item never wins the minimum.
i128 RectangularUnownedPenalty(int ell_in, int R);


// The largest epsilon EpsilonSchedule ever returns (eps_1 is clamped to it; it only matters for
// ell_in close to 62, where 2^ell_in * (M+1) does not fit in 64 bits).
inline constexpr int64_t kMaxScheduleEpsilon = int64_t{1} << 62;

// InvalidArgument unless start_divisor is kAuto or >= 1 and theta >= 2.
Status ValidateScheduleParams(const EpsilonScheduleParams& p);

// eps_1 > eps_2 > ... > eps_K = 1 in units of 1/(M+1) original units.
// eps_1 = min(kMaxScheduleEpsilon, ceil(2^ell_in * (M+1) / start_divisor)), then
// eps_{k+1} = max(1, floor(eps_k / theta)) until 1 is reached (eps_1 = 1 gives {1}). A kAuto
// start_divisor is resolved by `forward_only` (the resolved tuning's reverse_after == 0).
// Depends only on the public M, ell_in, params and tuning. Out-of-range arguments are clamped
// (M >= 1, 2 <= ell_in <= 62, start_divisor >= 1, theta >= 2); PlainBertsekas refuses them
// instead.
std::vector<int64_t> EpsilonSchedule(int M, int ell_in, const EpsilonScheduleParams& p,
                                     bool forward_only);

struct PlainAuctionResult {
  // Per real robot (size n): its task index in [0, m), or -1 for no task (matched to a dummy).
  std::vector<int> assignment;
  int iterations = 0;                // total over all phases
  // bertsekas: iterations of each phase (each >= 1); paper: empty.
  std::vector<int> phase_iterations;
  int reverse_iterations = 0;  // bertsekas: how many of the iterations were reverse ones
};

// OK iff n >= 1, m >= 1, every row has m values, every value is in [-2^(ell_in-1),
// 2^(ell_in-1)) and 2 <= ell_in <= 62. Messages name rows and tasks (0-based), never values.
Status ValidateAuctionInput(const std::vector<std::vector<int64_t>>& values, int ell_in);

// M = max(n, m) and the M x M matrix padded with zero rows (dummy robots n..M-1) and zero
// columns (dummy tasks m..M-1). Expects a matrix that passed ValidateAuctionInput (missing
// entries of short rows become 0). *M may be null.
std::vector<std::vector<int64_t>> PadToSquare(const std::vector<std::vector<int64_t>>& values,
                                              int* M);

// bertsekas (doc/auction.md): Jacobi forward (and, when stuck, reverse) auction with epsilon
// scaling over EpsilonSchedule(M, ell_in, schedule), values scaled by M (M+1). Errors:
// InvalidArgument (input, schedule or tuning parameters, max_iterations < 1),
// ResourceExhausted("iteration cap of N reached"), Internal if a value left the comparison range
// (BertsekasCompareBits; a bug, not an input error).
Result<PlainAuctionResult> PlainBertsekas(const std::vector<std::vector<int64_t>>& values,
                                          int ell_in, const EpsilonScheduleParams& schedule,
                                          int max_iterations, const BertsekasTuning& tuning = {});

// The rectangular auction as the fixed-iteration mode runs it: one forward phase from equal
// prices with eps = 1 until done (no epsilon scaling, which would need an oblivious phase
// schedule). For tests; n != m.
Result<PlainAuctionResult> PlainRectangularOnePhase(const std::vector<std::vector<int64_t>>& values,
                                                    int ell_in, int max_iterations);

// The same auction with an explicit epsilon list in units of 1/(M+1) original units (for
// experiments). Every entry must be >= 1 and the last must be 1 (so the result is an exact
// optimum); the list need not be strictly decreasing.
Result<PlainAuctionResult> PlainBertsekasWithSchedule(
    const std::vector<std::vector<int64_t>>& values, int ell_in,
    const std::vector<int64_t>& eps_scaled, int max_iterations,
    const BertsekasTuning& tuning = {});

// Bit length of the differences the paper auction compares (keys u * 2^r + rho within a row,
// utility gaps), for values of ell_in bits, r_bits of noise and the increment eps:
//   r_bits + max(ell_in + 1, ceil(log2(eps))) + 2.
// Prices are not bounded (they can all rise together), but their differences are: |p_j - p_k|
// <= D + eps with D < 2^ell_in the value spread, so keys within a row differ by less than
// (2^(ell_in + 1) + eps) 2^r_bits (proof at PlainPaper in auction_plain.cc). The plaintext
// reference checks this and fails with Internal otherwise.
int PaperCompareBits(int ell_in, int r_bits, int64_t eps);

// paper (doc/auction.md, Protocol 2, the paper's increment rule) with fresh tie-breaking noise
// every iteration: utilities u = v - p in original units; robot i picks the first maximum of the
// key u_ij * 2^r_bits + perturbations[it][i][j], so the noise only decides between equal
// utilities; delta_i = u_i(1) - u_i(2) (true utilities); inc = min_i delta_i, inc <= 1 -> eps;
// p_j += inc where task j was chosen more than once. perturbations[it] is the M x M matrix
// (padded size) with entries in [0, 2^r_bits) used in iteration it (0-based), 0 <= r_bits <= 32;
// eps >= 1 in original units. The `exact` and `schwartz-zippel` match tests decide identically
// in plaintext, so there is one function.
// Errors: InvalidArgument (input, parameters, a malformed perturbation matrix, or
// "not enough perturbations" when iteration it is due, it < max_iterations, and
// it >= perturbations.size()), ResourceExhausted("iteration cap of N reached"), OutOfRange if a
// price would exceed 2^90 (unreachable for sane parameters), Internal if a key left the
// comparison range of PaperCompareBits (a bug, not an input error).
Result<PlainAuctionResult> PlainPaper(
    const std::vector<std::vector<int64_t>>& values, int ell_in,
    const std::vector<std::vector<std::vector<int64_t>>>& perturbations, int r_bits, int64_t eps,
    int max_iterations);

// `count` M x M matrices with entries uniform in [0, 2^r) (0 <= r <= 32; all 0 for r = 0), for
// tests and studies: entry = top r bits of one std::mt19937_64(seed) output, drawn matrix by
// matrix, row by row. Deterministic across standard libraries, and prefix-stable: the first k
// matrices are the same for every count >= k. Empty if M < 1 or count < 1 (r is clamped).
std::vector<std::vector<std::vector<int64_t>>> PerturbationsFromSeed(int M, int r, int count,
                                                                     uint64_t seed);

}  // namespace privauction
