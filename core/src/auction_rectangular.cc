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
#include "privauction/auction_plain.h"
#include "privauction/comparison.h"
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
  ProductSums local = c.e.Sums(2 * R + RC);
  for (int r = 0; r < R; ++r) {
    Fp bidding = f.One();
    for (int k = 0; k < C; ++k) bidding = f.Sub(bidding, s.owner[r][k]);
    for (int k = 0; k < C; ++k) {
      const Fp a = mx.best_onehot[r * C + k];
      local.Add(r, a, c.V[r][k]);
      local.Add(2 * R + r * C + k, a, bidding);
      if (!b.tournament) local.Add(R + r, mx.second_onehot[r * C + k], u[r][k]);
    }
  }
  PA_ASSIGN_OR_RETURN(Shares r1, c.e.ReshareSums(local));
  RectBest out;
  out.x = Part(r1, 0, R);
  out.w2 = b.tournament ? mx.second : Part(r1, R, R);
  out.beta = Part(r1, 2 * R, RC);
  return out;
}

// One forward iteration; returns the new state and [every bidder holds an item].
// eps in units of V = v (R + 1): 1 is 1/(R+1) original units.
Result<std::pair<RectState, Fp>> RectIteration(Ctx& c, const RectShape& b, PrepSupply& prep,
                                               const RectState& s, Fp eps) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int R = b.R, C = b.C;
  const size_t RC = static_cast<size_t>(R) * C;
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
  ProductSums local = e.Sums(2 * RC + C);
  for (int k = 0; k < C; ++k) {
    const Fp has = f.Sub(f.One(), none[k]);
    for (int r = 0; r < R; ++r) {
      const Fp w = cmx.best_onehot[k * R + r];
      local.Add(r * C + k, w, best.beta[r * C + k]);
      local.Add(RC + r * C + k, has, s.owner[r][k]);
      if (!b.tournament) local.Add(2 * RC + k, w, cols[k][r]);
    }
  }
  PA_ASSIGN_OR_RETURN(Shares r3, e.ReshareSums(local));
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

// ---- the reverse clean-up after the scaled phases (auction_plain.cc, RectangularRun) ----------

// The best and (need_second) runner-up values of `vectors` at mx's one-hot positions: the
// tournament has them; all pairs forms them as inner products (one round).
Result<std::pair<Shares, Shares>> MaxValues(Ctx& c, const RectShape& b,
                                            const std::vector<Shares>& vectors, const Maxima& mx,
                                            bool need_second) {
  if (b.tournament) return std::make_pair(mx.best, need_second ? mx.second : Shares{});
  const size_t K = vectors.size(), L = vectors.empty() ? 0 : vectors[0].size();
  ProductSums local = c.e.Sums((need_second ? 2 : 1) * K);
  for (size_t k = 0; k < K; ++k) {
    for (size_t l = 0; l < L; ++l) {
      local.Add(k, mx.best_onehot[k * L + l], vectors[k][l]);
      if (need_second) {
        local.Add(K + k, mx.second_onehot[k * L + l], vectors[k][l]);
      }
    }
  }
  PA_ASSIGN_OR_RETURN(Shares r, c.e.ReshareSums(local));
  return std::make_pair(Part(r, 0, K), need_second ? Part(r, K, K) : Shares{});
}

struct CleanUpState {
  RectState s;
  Shares profits;  // per bidder
  Fp lambda;       // the least owned price, fixed for the clean-up
};

// lambda = min over owned items of p (an unowned item counts as p + W + eps_max + 1, above every
// owned price), and every bidder's profit V[r][item] - p_item.
Result<CleanUpState> StartCleanUp(Ctx& c, const RectShape& b, PrepSupply& prep, RectState s) {
  const Field& f = c.f;
  const int R = b.R, C = b.C;
  const Fp big = f.FromI128(RectangularUnownedPenalty(c.p.ell, R));
  std::vector<Shares> key(1, Shares(C));
  for (int k = 0; k < C; ++k) {
    Fp unowned = f.One();
    for (int r = 0; r < R; ++r) unowned = f.Sub(unowned, s.owner[r][k]);
    key[0][k] = f.Neg(f.Add(s.prices[k], f.Mul(unowned, big)));
  }
  PA_ASSIGN_OR_RETURN(Maxima mx, FindMaxima(c.e, b.tournament, b.D, c.diff_bits, prep, key, false));
  // One round: the profits, and (all pairs) the least key's value.
  ProductSums local = c.e.Sums(R + (b.tournament ? 0 : 1));
  for (int r = 0; r < R; ++r) {
    for (int k = 0; k < C; ++k) {
      local.Add(r, s.owner[r][k], f.Sub(c.V[r][k], s.prices[k]));
    }
  }
  if (!b.tournament) {
    for (int k = 0; k < C; ++k) local.Add(R, mx.best_onehot[k], key[0][k]);
  }
  PA_ASSIGN_OR_RETURN(Shares r1, c.e.ReshareSums(local));
  CleanUpState out{std::move(s), Part(r1, 0, R), f.Neg(b.tournament ? mx.best[0] : r1[R])};
  return out;
}

// One clean-up iteration; *done (opened) when no unowned item is priced above lambda, and then
// nothing else of the iteration runs.
Result<bool> CleanUpIteration(Ctx& c, const RectShape& b, PrepSupply& prep, CleanUpState& st) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int R = b.R, C = b.C;
  const size_t RC = static_cast<size_t>(R) * C;
  const Fp eps = f.One();
  RectState& s = st.s;
  // Every item's best bidder by V[r][j] - pi_r, with runner-up, and [p_j > lambda].
  std::vector<Shares> cols(C, Shares(R));
  Shares above(C), unowned(C, f.One());
  for (int k = 0; k < C; ++k) {
    for (int r = 0; r < R; ++r) {
      cols[k][r] = f.Sub(c.V[r][k], st.profits[r]);
      unowned[k] = f.Sub(unowned[k], s.owner[r][k]);
    }
    above[k] = f.Sub(st.lambda, s.prices[k]);
  }
  Shares gt;
  PA_ASSIGN_OR_RETURN(Maxima mx, FindMaxima(e, b.tournament, b.D, c.diff_bits, prep, cols, true,
                                            above, &gt));
  PA_ASSIGN_OR_RETURN(auto bo, MaxValues(c, b, cols, mx, true));
  const Shares& beta = bo.first;
  const Shares& omega = bo.second;
  PA_ASSIGN_OR_RETURN(Shares bidding, e.Mul(unowned, gt));
  // [beta > lambda + eps] (an offer, else the price drops to lambda), [omega - eps > lambda] (the
  // offered price is omega - eps, else lambda), and [nobody bids] = [count - 1 < 0].
  Shares tests(2 * C + 1);
  Fp count_minus_one = f.Neg(f.One());
  for (int k = 0; k < C; ++k) {
    tests[k] = f.Sub(f.Add(st.lambda, eps), beta[k]);
    tests[C + k] = f.Add(f.Sub(st.lambda, omega[k]), eps);
    count_minus_one = f.Add(count_minus_one, bidding[k]);
  }
  tests[2 * C] = count_minus_one;
  PA_ASSIGN_OR_RETURN(Shares lt, LessThanZero(e, tests, c.diff_bits, prep.ltz()));
  PA_ASSIGN_OR_RETURN(std::vector<Fp> done, e.Open({lt[2 * C]}, "done"));
  if (done[0] == f.One()) return true;
  // price'_j = lambda + g_j (omega_j - eps - lambda); o_j = bidding_j d_j.
  Shares l4, r4;
  for (int k = 0; k < C; ++k) {
    l4.push_back(lt[C + k]);
    r4.push_back(f.Sub(f.Sub(omega[k], eps), st.lambda));
  }
  for (int k = 0; k < C; ++k) {
    l4.push_back(bidding[k]);
    r4.push_back(lt[k]);
  }
  PA_ASSIGN_OR_RETURN(Shares m4, e.Mul(l4, r4));
  Shares offer_price(C), offers(C), drop(C);
  for (int k = 0; k < C; ++k) {
    offer_price[k] = f.Add(st.lambda, m4[k]);
    offers[k] = m4[C + k];
    drop[k] = f.Sub(bidding[k], offers[k]);
  }
  // gamma_jr = [item j offers to bidder r]; a dropping item's price change lambda - p_j.
  Shares l5, r5;
  for (int k = 0; k < C; ++k) {
    for (int r = 0; r < R; ++r) {
      l5.push_back(mx.best_onehot[k * R + r]);
      r5.push_back(offers[k]);
    }
  }
  for (int k = 0; k < C; ++k) {
    l5.push_back(drop[k]);
    r5.push_back(f.Sub(st.lambda, s.prices[k]));
  }
  PA_ASSIGN_OR_RETURN(Shares m5, e.Mul(l5, r5));
  // E_rj = gamma_jr (beta_j - price'_j): what bidder r gains over its profit by taking the
  // offer; Zr_jr = gamma_jr (price'_j - p_j).
  Shares l6, r6;
  for (int k = 0; k < C; ++k) {
    for (int r = 0; r < R; ++r) {
      l6.push_back(m5[k * R + r]);
      r6.push_back(f.Sub(beta[k], offer_price[k]));
      l6.push_back(m5[k * R + r]);
      r6.push_back(f.Sub(offer_price[k], s.prices[k]));
    }
  }
  PA_ASSIGN_OR_RETURN(Shares m6, e.Mul(l6, r6));
  // Every bidder's best offer (ties to the lowest item; a non-offer counts as its profit, which
  // every real offer exceeds) and whether it got any.
  std::vector<Shares> rows(R, Shares(C));
  Shares offers_minus_one(R, f.Neg(f.One()));
  for (int r = 0; r < R; ++r) {
    for (int k = 0; k < C; ++k) {
      rows[r][k] = f.Add(st.profits[r], m6[2 * (k * R + r)]);
      offers_minus_one[r] = f.Add(offers_minus_one[r], m5[k * R + r]);
    }
  }
  Shares none;
  PA_ASSIGN_OR_RETURN(Maxima rmx, FindMaxima(e, b.tournament, b.D, c.diff_bits, prep, rows, false,
                                             offers_minus_one, &none));
  // owner' = acc + owner - has owner, acc_rj = win_rj gamma_jr; price'_j = p_j + drop change +
  // sum_r win_rj Zr_jr; profit'_r = the best offer (or the profit).
  ProductSums local = e.Sums(2 * RC + C + (b.tournament ? 0 : R));
  for (int r = 0; r < R; ++r) {
    const Fp has = f.Sub(f.One(), none[r]);
    for (int k = 0; k < C; ++k) {
      const Fp w = rmx.best_onehot[r * C + k];
      local.Add(r * C + k, w, m5[k * R + r]);
      local.Add(RC + r * C + k, has, s.owner[r][k]);
      local.Add(2 * RC + k, w, m6[2 * (k * R + r) + 1]);
      if (!b.tournament) local.Add(2 * RC + C + r, w, rows[r][k]);
    }
  }
  PA_ASSIGN_OR_RETURN(Shares r7, e.ReshareSums(local));
  for (int r = 0; r < R; ++r) {
    for (int k = 0; k < C; ++k) {
      s.owner[r][k] = f.Sub(f.Add(r7[r * C + k], s.owner[r][k]), r7[RC + r * C + k]);
    }
    st.profits[r] = b.tournament ? rmx.best[r] : r7[2 * RC + C + r];
  }
  for (int k = 0; k < C; ++k) {
    s.prices[k] = f.Add(f.Add(s.prices[k], m5[RC + k]), r7[2 * RC + k]);
  }
  return false;
}

// Comparisons of one clean-up iteration (and of its start, which runs once): the items' maxima
// with runner-up and [p > lambda], the three tests, the bidders' maxima and their "no offer"
// tests; lambda's minimum.
size_t CleanUpLtzPerIter(const RectShape& b) {
  const std::vector<size_t> items(b.C, b.R), bidders(b.R, b.C), one(1, b.C);
  const size_t maxima = b.tournament ? TournamentComparisons(items, true) +
                                           TournamentComparisons(bidders, false) +
                                           TournamentComparisons(one, false)
                                     : PairwiseComparisons(items) + PairwiseComparisons(bidders) +
                                           PairwiseComparisons(one);
  return maxima + 3 * static_cast<size_t>(b.C) + 1 + b.R;
}
// All pairs reads C R ranks of the items (best and runner-up), R C of the bidders and C of
// lambda's vector.
size_t CleanUpPowersPerIter(const RectShape& b) {
  return b.tournament ? 1 : 3 * static_cast<size_t>(b.R) * b.C + b.C;
}

// Open-ended: the quick phase, and when it does not finish, the scaled phases and the clean-up.
Result<Matrix> RunOpenEnded(Ctx& c, const RectShape& b, PrepSupply& prep, RectState s,
                            int* iterations) {
  Engine& e = c.e;
  const Field& f = c.f;
  int it = 0;
  auto cap_reached = [&]() {
    return Status::ResourceExhausted("iteration cap of " + std::to_string(c.p.max_iterations) +
                                     " reached");
  };
  // One forward phase with eps until done (or, quick > 0, at most `quick` iterations).
  auto phase = [&](Fp eps, int quick) -> Result<bool> {
    for (int k = 0; quick == 0 || k < quick; ++k) {
      if (it >= c.p.max_iterations) return cap_reached();
      c.Preparing(it + 1);
      PA_RETURN_IF_ERROR(prep.Ensure(1));
      ++it;
      c.Began(it);
      PA_ASSIGN_OR_RETURN(auto step, RectIteration(c, b, prep, s, eps));
      s = std::move(step.first);
      PA_ASSIGN_OR_RETURN(std::vector<Fp> done, e.Open({step.second}, "done"));
      if (done[0] == f.One()) return true;
    }
    return false;
  };
  PA_ASSIGN_OR_RETURN(bool quick_done, phase(f.One(), kRectangularQuickIterations));
  if (quick_done) {
    *iterations = it;
    return s.owner;
  }
  for (int64_t eps : RectangularSchedule(c.p.ell, b.R)) {
    s.owner.assign(b.R, Shares(b.C, f.Zero()));
    PA_RETURN_IF_ERROR(phase(f.FromInt(eps), 0).status());
  }
  PrepSupply clean(e, c.p.variants.squares, c.diff_bits, c.p.kappa, b.tournament ? 1 : b.C,
                   CleanUpLtzPerIter(b), CleanUpPowersPerIter(b));
  PA_RETURN_IF_ERROR(clean.Ensure(1));
  PA_ASSIGN_OR_RETURN(CleanUpState st, StartCleanUp(c, b, clean, std::move(s)));
  WipeOnExit wipe(st.profits);
  while (true) {
    if (it >= c.p.max_iterations) return cap_reached();
    c.Preparing(it + 1);
    PA_RETURN_IF_ERROR(clean.Ensure(1));
    ++it;
    c.Began(it);
    PA_ASSIGN_OR_RETURN(bool done, CleanUpIteration(c, b, clean, st));
    if (done) break;
  }
  *iterations = it;
  return st.s.owner;
}

}  // namespace

Result<Matrix> RunRectangular(Ctx& c, int rows, int cols, int* iterations) {
  const Field& f = c.f;
  const RectShape b = RectShapeOf(rows, cols, c.p.variants.argmax);
  PrepSupply prep(c.e, c.p.variants.squares, c.diff_bits, c.p.kappa, b.D, RectLtzPerIter(b),
                  RectPowersPerIter(b));
  RectState s{Shares(b.C, f.Zero()), Matrix(b.R, Shares(b.C, f.Zero()))};
  const int fixed = c.p.fixed_iterations;
  if (fixed == 0) return RunOpenEnded(c, b, prep, std::move(s), iterations);
  // The fixed-iteration mode runs one phase at eps = 1 from equal prices (exact on its own; the
  // scaled phases would need an oblivious schedule). A state where every bidder holds an item
  // is a fixed point of the iteration (nobody bids, no item changes hands, no price moves), so
  // it needs no freezing: it runs `fixed` iterations and opens only the last [done].
  for (int it = 0; it < fixed; ++it) {
    c.Preparing(it + 1);
    PA_RETURN_IF_ERROR(prep.Ensure(fixed - it));
    c.Began(it + 1);
    PA_ASSIGN_OR_RETURN(auto step, RectIteration(c, b, prep, s, f.One()));
    s = std::move(step.first);
    if (it + 1 < fixed) continue;
    PA_ASSIGN_OR_RETURN(std::vector<Fp> done, c.e.Open({step.second}, "finished"));
    if (done[0] == f.One()) {
      *iterations = fixed;
      return s.owner;
    }
  }
  return Status::ResourceExhausted("auction not finished within the fixed " +
                                   std::to_string(fixed) + " iterations");
}

}  // namespace privauction::internal
