// The rectangular auction on shares (doc/auction.md, "Rectangular shapes"): for n != m the
// smaller side (R bidders) bids for the larger side's C items by the Jacobi forward auction from
// equal prices with one epsilon. No padding, no dummy bidders. The plaintext reference
// (auction_plain.cc, RectangularRun) makes the same decisions in the same order; its comment
// explains why the result is an exact optimum.

#include <algorithm>
#include <string>
#include <utility>

#include "auction_internal.h"
#include "privauction/argmax.h"
#include "privauction/small_range.h"

namespace privauction::internal {

namespace {

struct RectState {
  Shares prices;  // per item (C)
  Matrix owner;   // owner[r][c] = [bidder r holds item c], R x C
};

struct RectShape {
  int R, C;
  bool tournament;
  int D;  // power-tuple degree: all pairs ranks 0..C-1, the unassigned count 0..R
};

RectShape RectShapeOf(int R, int C, ArgmaxMethod argmax) {
  const bool tournament = argmax == ArgmaxMethod::kTournament;
  return RectShape{R, C, tournament, tournament ? R : C};
}

// The bidders' maxima with runner-up, the items' maxima and one "no bid" test per item.
size_t RectLtzPerIter(const RectShape& b) {
  const std::vector<size_t> rows(b.R, b.C), cols(b.C, b.R);
  return b.tournament ? TournamentComparisons(rows, true) + TournamentComparisons(cols, false) + b.C
                      : PairwiseComparisons(rows) + PairwiseComparisons(cols) + b.C;
}
// All pairs reads R C ranks of the rows (best and runner-up) and C R of the columns; then the
// done test.
size_t RectPowersPerIter(const RectShape& b) {
  return (b.tournament ? 0 : 2 * static_cast<size_t>(b.R) * b.C) + 1;
}

Shares Part(const Shares& v, size_t at, size_t count) {
  return Shares(v.begin() + at, v.begin() + at + count);
}

// Every bidder's best item, its value there, its runner-up utility and [it bids there]
// (round 1: x_r = V[r][c*], w2_r for all pairs, beta_rc = a_rc bidding_r).
struct RectBest {
  Shares x, w2, beta;  // beta[r * C + c]
};

Result<RectBest> BestItems(Ctx& c, const RectShape& b, const RectState& s, const Matrix& u,
                           const Maxima& mx) {
  const Field& f = c.f;
  const int R = b.R, C = b.C;
  const size_t RC = static_cast<size_t>(R) * C;
  Shares local(2 * R + RC, f.Zero());
  for (int r = 0; r < R; ++r) {
    Fp bidding = f.One();
    for (int k = 0; k < C; ++k) bidding = f.Sub(bidding, s.owner[r][k]);
    for (int k = 0; k < C; ++k) {
      const Fp a = mx.best_onehot[r * C + k];
      local[r] = f.Add(local[r], f.Mul(a, c.V[r][k]));
      local[2 * R + r * C + k] = f.Mul(a, bidding);
      if (!b.tournament) local[R + r] = f.Add(local[R + r], f.Mul(mx.second_onehot[r * C + k], u[r][k]));
    }
  }
  PA_ASSIGN_OR_RETURN(Shares r1, c.e.Reshare(local));
  RectBest out;
  out.x = Part(r1, 0, R);
  out.w2 = b.tournament ? mx.second : Part(r1, R, R);
  out.beta = Part(r1, 2 * R, RC);
  return out;
}

// One forward iteration; returns the new state and [every bidder holds an item].
Result<std::pair<RectState, Fp>> RectIteration(Ctx& c, const RectShape& b, PrepSupply& prep,
                                               const RectState& s) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int R = b.R, C = b.C;
  const size_t RC = static_cast<size_t>(R) * C;
  const Fp eps = f.One();  // 1/(R+1) original units: V = v (R + 1)
  Matrix u(R, Shares(C));
  for (int r = 0; r < R; ++r) {
    for (int k = 0; k < C; ++k) u[r][k] = f.Sub(c.V[r][k], s.prices[k]);
  }
  PA_ASSIGN_OR_RETURN(Maxima mx, FindMaxima(e, b.tournament, b.D, c.diff_bits, prep, u, true));
  PA_ASSIGN_OR_RETURN(RectBest best, BestItems(c, b, s, u, mx));
  // Round 2: B_rc - p_c = beta_rc (bid_r - p_c), bid_r = x_r - w2_r + eps. A non-bid counts as
  // the item's price, which every real bid exceeds.
  Shares lhs, rhs;
  for (int r = 0; r < R; ++r) {
    const Fp bid = f.Add(f.Sub(best.x[r], best.w2[r]), eps);
    for (int k = 0; k < C; ++k) {
      lhs.push_back(best.beta[r * C + k]);
      rhs.push_back(f.Sub(bid, s.prices[k]));
    }
  }
  PA_ASSIGN_OR_RETURN(Shares m2, e.Mul(lhs, rhs));
  Matrix cols(C, Shares(R));
  Shares count_minus_one(C, f.Neg(f.One()));
  for (int r = 0; r < R; ++r) {
    for (int k = 0; k < C; ++k) {
      cols[k][r] = f.Add(m2[r * C + k], s.prices[k]);
      count_minus_one[k] = f.Add(count_minus_one[k], best.beta[r * C + k]);
    }
  }
  // Every item's highest bid (ties to the lowest bidder) and whether it got any.
  Shares none;
  PA_ASSIGN_OR_RETURN(Maxima cmx, FindMaxima(e, b.tournament, b.D, c.diff_bits, prep, cols, false,
                                             count_minus_one, &none));
  // Round 3: owner' = win beta + owner - has owner; price'_c = sum_r win_cr B_cr (all pairs;
  // the tournament gives the maximum).
  Shares local(2 * RC + C, f.Zero());
  for (int k = 0; k < C; ++k) {
    const Fp has = f.Sub(f.One(), none[k]);
    for (int r = 0; r < R; ++r) {
      const Fp w = cmx.best_onehot[k * R + r];
      local[r * C + k] = f.Mul(w, best.beta[r * C + k]);
      local[RC + r * C + k] = f.Mul(has, s.owner[r][k]);
      if (!b.tournament) local[2 * RC + k] = f.Add(local[2 * RC + k], f.Mul(w, cols[k][r]));
    }
  }
  PA_ASSIGN_OR_RETURN(Shares r3, e.Reshare(local));
  RectState next{Shares(C), Matrix(R, Shares(C))};
  Fp unassigned = f.FromInt(R);
  for (int r = 0; r < R; ++r) {
    for (int k = 0; k < C; ++k) {
      next.owner[r][k] = f.Sub(f.Add(r3[r * C + k], s.owner[r][k]), r3[RC + r * C + k]);
      unassigned = f.Sub(unassigned, next.owner[r][k]);
    }
  }
  for (int k = 0; k < C; ++k) next.prices[k] = b.tournament ? cmx.best[k] : r3[2 * RC + k];
  PA_ASSIGN_OR_RETURN(std::vector<Shares> done, EvalSmallRange(e, {unassigned}, prep.powers(),
                                                               {IndicatorTable(f, b.D, 0)}));
  return std::make_pair(std::move(next), done[0][0]);
}

}  // namespace

Result<Matrix> RunRectangular(Ctx& c, int rows, int cols, int* iterations) {
  const Field& f = c.f;
  const RectShape b = RectShapeOf(rows, cols, c.p.variants.argmax);
  PrepSupply prep(c.e, c.p.variants.squares, c.diff_bits, c.p.kappa, b.D, RectLtzPerIter(b),
                  RectPowersPerIter(b));
  RectState s{Shares(b.C, f.Zero()), Matrix(b.R, Shares(b.C, f.Zero()))};
  const int fixed = c.p.fixed_iterations;
  const int cap = fixed > 0 ? fixed : c.p.max_iterations;
  // A state where every bidder holds an item is a fixed point of the iteration (nobody bids,
  // no item changes hands, no price moves), so the fixed-iteration mode needs no freezing: it
  // runs `fixed` iterations and opens only the last [done].
  for (int it = 0; it < cap; ++it) {
    PA_RETURN_IF_ERROR(prep.Ensure(fixed > 0 ? fixed - it : 1));
    PA_ASSIGN_OR_RETURN(auto step, RectIteration(c, b, prep, s));
    s = std::move(step.first);
    if (fixed > 0 && it + 1 < fixed) continue;
    PA_ASSIGN_OR_RETURN(std::vector<Fp> done, c.e.Open({step.second}, fixed > 0 ? "finished" : "done"));
    if (done[0] == f.One()) {
      *iterations = it + 1;
      return s.owner;
    }
  }
  if (fixed > 0) {
    return Status::ResourceExhausted("auction not finished within the fixed " +
                                     std::to_string(fixed) + " iterations");
  }
  return Status::ResourceExhausted("iteration cap of " + std::to_string(c.p.max_iterations) +
                                   " reached");
}

}  // namespace privauction::internal
