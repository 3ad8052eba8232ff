// The bertsekas auction on shares (doc/auction.md, "How it runs on shares"). The plaintext
// reference (auction_plain.cc, BertsekasRun) makes the same decisions in the same order; its
// comment explains why the result is an exact optimum.

#include "auction_internal.h"

#include <algorithm>
#include <string>

#include "privauction/argmax.h"
#include "privauction/small_range.h"

namespace privauction::internal {

namespace {

struct BertsekasState {
  Shares prices;   // p, per task
  Shares profits;  // pi, per robot (used by reverse iterations)
  Matrix owner;    // owner[i][j] = [robot i holds task j]
  Fp forward;      // [the next iteration is a forward one]
  Fp stall;        // forward iterations without a new assignment, in [0, reverse_after]
};

struct BertsekasShape {
  int M;
  bool reverse;  // reverse iterations on (reverse_after > 0)
  int T;         // reverse_after
  int D;         // power-tuple degree: ranks 0..M-1, counts 0..M, stall 0..T
  bool tournament;  // ArgmaxMethod::kTournament
};

BertsekasShape ShapeOf(const BertsekasTuning& t, int M, ArgmaxMethod argmax) {
  const int T = t.reverse_after;
  return BertsekasShape{M, T > 0, T, std::max(M, T), argmax == ArgmaxMethod::kTournament};
}

// Per side (forward; reverse doubles it): the row maxima with runner-up, the column maxima, and
// one "no bid" test per column.
size_t BertsekasLtzPerIter(const BertsekasShape& b) {
  const std::vector<size_t> lengths(b.M, b.M);
  const size_t per_side =
      b.tournament ? TournamentComparisons(lengths, true) + TournamentComparisons(lengths, false) + b.M
                   : 2 * PairwiseComparisons(lengths) + b.M;
  return b.reverse ? 2 * per_side : per_side;
}
// Small-range evaluations: all pairs reads 2 M^2 ranks per side (best and runner-up rows, best
// columns share one), tournaments none; then the stall and the two end-of-iteration tests
// (reverse), or the done test.
size_t BertsekasPowersPerIter(const BertsekasShape& b) {
  const size_t M = static_cast<size_t>(b.M);
  const size_t ranks = b.tournament ? 0 : 2 * M * M;
  return b.reverse ? 2 * ranks + 3 : ranks + 1;
}

// One sweep of the start prices: profits = row maxima of V - p, then prices = column runners-up
// of V - profits (M = 1: the maximum).
Status StartSweep(Ctx& c, const BertsekasShape& b, PrepSupply& prep, BertsekasState& s) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int M = c.M;
  PA_RETURN_IF_ERROR(prep.Ensure(1));
  Matrix u(M, Shares(M));
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) u[i][j] = f.Sub(c.V[i][j], s.prices[j]);
  }
  PA_ASSIGN_OR_RETURN(Maxima rows, FindMaxima(e, b.tournament, b.D, c.diff_bits, prep, u, false));
  if (b.tournament) {
    s.profits = rows.best;
  } else {
    ProductSums local = e.Sums(M);
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < M; ++j) {
        local.Add(i, rows.best_onehot[i * M + j], u[i][j]);
      }
    }
    PA_ASSIGN_OR_RETURN(s.profits, e.ReshareSums(local));
  }
  Matrix r(M, Shares(M));  // r[j][i] = V[i][j] - pi_i
  for (int j = 0; j < M; ++j) {
    for (int i = 0; i < M; ++i) r[j][i] = f.Sub(c.V[i][j], s.profits[i]);
  }
  PA_ASSIGN_OR_RETURN(Maxima cols, FindMaxima(e, b.tournament, b.D, c.diff_bits, prep, r, true));
  if (b.tournament) {
    s.prices = cols.second;
    return Status::Ok();
  }
  ProductSums local2 = e.Sums(M);
  for (int j = 0; j < M; ++j) {
    for (int i = 0; i < M; ++i) {
      local2.Add(j, cols.second_onehot[j * M + i], r[j][i]);
    }
  }
  PA_ASSIGN_OR_RETURN(s.prices, e.ReshareSums(local2));
  return Status::Ok();
}

// Start state: prices = column means of V (exact: V = v M (M+1)), then the sweeps.
Result<BertsekasState> BertsekasStart(Ctx& c, const BertsekasShape& b, PrepSupply& prep) {
  const Field& f = c.f;
  const int M = c.M;
  BertsekasState s{Shares(M, f.Zero()), Shares(M, f.Zero()), Matrix(M, Shares(M, f.Zero())),
                   f.One(), f.Zero()};
  c.e.SetCostPhase("start");
  if (c.tuning.mean_start) {
    const Fp inv_m = f.Inv(f.FromInt(M));  // exact: every column sum is a multiple of M
    for (int j = 0; j < M; ++j) {
      Fp sum = f.Zero();
      for (int i = 0; i < M; ++i) sum = f.Add(sum, c.V[i][j]);
      s.prices[j] = f.Mul(sum, inv_m);
    }
  }
  for (int k = 0; k < c.tuning.start_sweeps; ++k) {
    c.e.SetPhase("start sweep " + std::to_string(k + 1));  // names an integrity failure
    PA_RETURN_IF_ERROR(StartSweep(c, b, prep, s));
  }
  return s;
}

// [s + 1 < T] over s in {0..D}.
std::vector<Fp> StallTable(const Field& f, int D, int T) {
  std::vector<Fp> t(D + 1, f.Zero());
  for (int x = 0; x <= D; ++x) {
    if (x + 1 < T) t[x] = f.One();
  }
  return t;
}

Shares Slice(const Shares& v, size_t at, size_t count) {
  return Shares(v.begin() + at, v.begin() + at + count);
}

// What one iteration derives locally from the state, before any round.
struct IterationInputs {
  Shares bidding;        // [robot i holds no task]
  Shares offering;       // [task j has no owner]
  Fp unassigned_before;  // number of robots without a task
  Matrix u;              // u[i][j] = V[i][j] - p_j
  Matrix r;              // r[j][i] = V[i][j] - pi_i
};

// The number of robots without a task: M - sum of owner.
Fp Unassigned(const Field& f, const Matrix& owner) {
  Fp unassigned = f.FromInt(static_cast<int64_t>(owner.size()));
  for (const Shares& row : owner) {
    for (const Fp& o : row) unassigned = f.Sub(unassigned, o);
  }
  return unassigned;
}

IterationInputs LocalInputs(const Ctx& c, const BertsekasState& s) {
  const Field& f = c.f;
  const int M = c.M;
  IterationInputs in{Shares(M, f.One()), Shares(M, f.One()), Unassigned(f, s.owner),
                     Matrix(M, Shares(M)), Matrix(M, Shares(M))};
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) {
      in.bidding[i] = f.Sub(in.bidding[i], s.owner[i][j]);
      in.offering[j] = f.Sub(in.offering[j], s.owner[i][j]);
      in.u[i][j] = f.Sub(c.V[i][j], s.prices[j]);
      in.r[j][i] = f.Sub(c.V[i][j], s.profits[i]);
    }
  }
  return in;
}

// The values at the best and runner-up positions (round 1). Forward: x_i = V[i][j*], w1_i, w2_i
// and beta_ij = a_ij bidding_i; reverse: y_j = V[i*][j], b2_j, gamma_ji = c_ji offering_j, and
// h = forward [stall + 1 < T]. The tournament already gives w1, w2 and b2.
struct BestValues {
  Shares x, w1, w2, beta;  // beta[i * M + j]
  Shares y, b2, gamma;     // reverse only; gamma[j * M + i]
  Fp h;                    // reverse only
};

// Round 1 (one reshare). `mx` holds the robots' best / runner-up one-hots row-major at [0, MM)
// and, with reverse iterations, the tasks' task-major at [MM, 2 MM).
Result<BestValues> ValuesAtBest(Ctx& c, const BertsekasShape& b, const BertsekasState& s,
                                const IterationInputs& in, const Maxima& mx) {
  const int M = c.M;
  const size_t MM = static_cast<size_t>(M) * M;
  const Shares& best = mx.best_onehot;
  const Shares& second = mx.second_onehot;
  const size_t fwd_len = 3 * M + MM;
  ProductSums local = c.e.Sums(b.reverse ? fwd_len + 2 * M + MM + 1 : 2 * M + MM);
  const size_t o_w1 = 2 * M + MM;  // only with reverse
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) {
      const Fp a = best[i * M + j];
      local.Add(i, a, c.V[i][j]);
      local.Add(2 * M + i * M + j, a, in.bidding[i]);
      if (b.tournament) continue;  // w2 and w1 come from the tournament
      local.Add(M + i, second[i * M + j], in.u[i][j]);
      if (b.reverse) local.Add(o_w1 + i, a, in.u[i][j]);
    }
  }
  if (b.reverse) {
    for (int j = 0; j < M; ++j) {
      for (int i = 0; i < M; ++i) {
        const Fp cj = best[MM + j * M + i];
        local.Add(fwd_len + j, cj, c.V[i][j]);
        if (!b.tournament) {
          local.Add(fwd_len + M + j, second[MM + j * M + i], in.r[j][i]);
        }
        local.Add(fwd_len + 2 * M + j * M + i, cj, in.offering[j]);
      }
    }
    local.Add(local.outputs() - 1, s.forward, mx.sr_extra[0]);
  }
  PA_ASSIGN_OR_RETURN(Shares r1, c.e.ReshareSums(local));
  BestValues v;
  v.x = Slice(r1, 0, M);
  v.w2 = b.tournament ? Slice(mx.second, 0, M) : Slice(r1, M, M);
  v.beta = Slice(r1, 2 * M, MM);
  if (!b.reverse) return v;
  v.w1 = b.tournament ? Slice(mx.best, 0, M) : Slice(r1, o_w1, M);
  v.y = Slice(r1, fwd_len, M);
  v.b2 = b.tournament ? Slice(mx.second, M, M) : Slice(r1, fwd_len + M, M);
  v.gamma = Slice(r1, fwd_len + 2 * M, MM);
  v.h = r1.back();
  return v;
}

// Every robot's bid on every task and (reverse) every task's offer to every robot, with the
// products the new states need.
struct Bids {
  Matrix cols;              // cols[j][i] = B_ij
  Shares count_minus_one;   // per task: the number of bids it got, minus one
  Shares Z;                 // reverse: Z[i * M + j]
  Shares L;                 // reverse: L[i]
  Matrix offers;            // reverse: offers[i][j] = O_ji
  Shares offers_minus_one;  // reverse: per robot, the number of offers it got, minus one
  Shares Zr;                // reverse: Zr[j * M + i]
};

// Round 2 (one multiplication round): B_ij - p_j = beta_ij (bid_i - p_j) with
// bid_i = x_i - w2_i + eps; with reverse also Z_ij = beta_ij (w2_i - eps - w1_i),
// L_i = bidding_i (w1_i - pi_i), O_ji - pi_i = gamma_ji (offer_j - pi_i) with
// offer_j = y_j - b2_j + eps, and Zr_ji = gamma_ji (b2_j - eps - p_j).
// A non-bid counts as the task's current price, which every real bid exceeds (bid >= price +
// eps), so a task without bids keeps its price; likewise a non-offer counts as the robot's
// current profit, which every real offer exceeds.
Result<Bids> PlaceBids(Ctx& c, const BertsekasShape& b, const BertsekasState& s, Fp eps,
                       const IterationInputs& in, const BestValues& v) {
  const Field& f = c.f;
  const int M = c.M;
  const size_t MM = static_cast<size_t>(M) * M;
  Shares lhs, rhs;
  for (int i = 0; i < M; ++i) {
    const Fp bid = f.Add(f.Sub(v.x[i], v.w2[i]), eps);
    for (int j = 0; j < M; ++j) {
      lhs.push_back(v.beta[i * M + j]);
      rhs.push_back(f.Sub(bid, s.prices[j]));
    }
  }
  if (b.reverse) {
    for (int i = 0; i < M; ++i) {
      const Fp won_profit = f.Sub(f.Sub(v.w2[i], eps), v.w1[i]);
      for (int j = 0; j < M; ++j) {
        lhs.push_back(v.beta[i * M + j]);
        rhs.push_back(won_profit);
      }
    }
    for (int i = 0; i < M; ++i) {
      lhs.push_back(in.bidding[i]);
      rhs.push_back(f.Sub(v.w1[i], s.profits[i]));
    }
    for (int j = 0; j < M; ++j) {
      const Fp offer = f.Add(f.Sub(v.y[j], v.b2[j]), eps);
      const Fp new_price = f.Sub(f.Sub(v.b2[j], eps), s.prices[j]);
      for (int i = 0; i < M; ++i) {
        lhs.push_back(v.gamma[j * M + i]);
        rhs.push_back(f.Sub(offer, s.profits[i]));
      }
      for (int i = 0; i < M; ++i) {
        lhs.push_back(v.gamma[j * M + i]);
        rhs.push_back(new_price);
      }
    }
  }
  PA_ASSIGN_OR_RETURN(Shares m2, c.e.Mul(lhs, rhs));
  Bids out{Matrix(M, Shares(M)), Shares(M, f.Neg(f.One())), {}, {}, {}, {}, {}};
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) {
      out.cols[j][i] = f.Add(m2[i * M + j], s.prices[j]);
      out.count_minus_one[j] = f.Add(out.count_minus_one[j], v.beta[i * M + j]);
    }
  }
  if (!b.reverse) return out;
  out.Z = Slice(m2, MM, MM);
  out.L = Slice(m2, 2 * MM, M);
  out.offers.assign(M, Shares(M));
  out.offers_minus_one.assign(M, f.Neg(f.One()));
  out.Zr.resize(MM);
  const size_t o_rev = 2 * MM + M;  // per task j: M offers, then M Zr
  for (int j = 0; j < M; ++j) {
    for (int i = 0; i < M; ++i) {
      out.offers[i][j] = f.Add(m2[o_rev + 2 * j * M + i], s.profits[i]);
      out.offers_minus_one[i] = f.Add(out.offers_minus_one[i], v.gamma[j * M + i]);
      out.Zr[j * M + i] = m2[o_rev + 2 * j * M + M + i];
    }
  }
  return out;
}

// The forward and (reverse iterations on) the reverse candidate state.
struct Candidates {
  BertsekasState forward;
  BertsekasState reverse;
};

// Round 3 (one reshare): the forward candidate (owner' = win beta + owner - has owner,
// price'_j = sum_i win_ij B_ij, profit'_i = pi_i + L_i + sum_j win_ij Z_ij) and the reverse
// one (owner' = acc gamma + owner - has owner, profit'_i = sum_j acc_ij O_ji,
// price'_j = p_j + sum_i acc_ij Zr_ji). `cmx` holds win[j * M + i] (forward), then
// acc[MM + i * M + j] (reverse); `none` whether each task (then each robot) got no bid (offer).
Result<Candidates> NewStates(Ctx& c, const BertsekasShape& b, const BertsekasState& s,
                             const BestValues& v, const Bids& bids, const Maxima& cmx,
                             const Shares& none) {
  const Field& f = c.f;
  const int M = c.M;
  const size_t MM = static_cast<size_t>(M) * M;
  const Shares& win = cmx.best_onehot;
  const size_t fsize = 2 * MM + (b.reverse ? 2 * M : M);
  ProductSums local3 = c.e.Sums(b.reverse ? 2 * fsize : fsize);
  const size_t o_fp = 2 * MM;         // forward prices
  const size_t o_fpi = 2 * MM + M;    // forward profit sums (reverse on)
  for (int j = 0; j < M; ++j) {
    const Fp has = f.Sub(f.One(), none[j]);
    for (int i = 0; i < M; ++i) {
      const Fp w = win[j * M + i];
      local3.Add(i * M + j, w, v.beta[i * M + j]);
      local3.Add(MM + i * M + j, has, s.owner[i][j]);
      if (!b.tournament) local3.Add(o_fp + j, w, bids.cols[j][i]);
      if (b.reverse) local3.Add(o_fpi + i, w, bids.Z[i * M + j]);
    }
  }
  const size_t base = fsize;
  if (b.reverse) {
    for (int i = 0; i < M; ++i) {
      const Fp has = f.Sub(f.One(), none[M + i]);
      for (int j = 0; j < M; ++j) {
        const Fp a = win[MM + i * M + j];
        local3.Add(base + i * M + j, a, v.gamma[j * M + i]);
        local3.Add(base + MM + i * M + j, has, s.owner[i][j]);
        local3.Add(base + o_fp + j, a, bids.Zr[j * M + i]);
        if (!b.tournament) {
          local3.Add(base + o_fpi + i, a, bids.offers[i][j]);
        }
      }
    }
  }
  PA_ASSIGN_OR_RETURN(Shares r3, c.e.ReshareSums(local3));
  Candidates out{{Shares(M), s.profits, Matrix(M, Shares(M)), f.One(), f.Zero()}, {}};
  BertsekasState& fw = out.forward;
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) {
      fw.owner[i][j] = f.Sub(f.Add(r3[i * M + j], s.owner[i][j]), r3[MM + i * M + j]);
    }
  }
  for (int j = 0; j < M; ++j) fw.prices[j] = b.tournament ? cmx.best[j] : r3[o_fp + j];
  if (!b.reverse) return out;
  for (int i = 0; i < M; ++i) fw.profits[i] = f.Add(f.Add(s.profits[i], bids.L[i]), r3[o_fpi + i]);
  BertsekasState& rv = out.reverse;
  rv = {Shares(M), Shares(M), Matrix(M, Shares(M)), f.One(), f.Zero()};
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) {
      rv.owner[i][j] = f.Sub(f.Add(r3[base + i * M + j], s.owner[i][j]), r3[base + MM + i * M + j]);
    }
    rv.profits[i] = b.tournament ? cmx.best[M + i] : r3[base + o_fpi + i];
  }
  for (int j = 0; j < M; ++j) rv.prices[j] = f.Add(s.prices[j], r3[base + o_fp + j]);
  return out;
}

// Reverse iterations on: rounds 4 to 6 pick the candidate by the shared direction bit and update
// the stall counter and the direction; returns the new state and [done].
Result<std::pair<BertsekasState, Fp>> SelectDirection(Ctx& c, const BertsekasShape& b,
                                                      PrepSupply& prep, const BertsekasState& s,
                                                      const Candidates& cand,
                                                      Fp unassigned_before, Fp h) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int M = c.M;
  const size_t MM = static_cast<size_t>(M) * M;
  const BertsekasState& fw = cand.forward;
  const BertsekasState& rv = cand.reverse;
  // Round 4: select new = rv + forward (fw - rv).
  Shares sl, sr;
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) {
      sl.push_back(s.forward);
      sr.push_back(f.Sub(fw.owner[i][j], rv.owner[i][j]));
    }
  }
  for (int k = 0; k < M; ++k) {
    sl.push_back(s.forward); sr.push_back(f.Sub(fw.prices[k], rv.prices[k]));
    sl.push_back(s.forward); sr.push_back(f.Sub(fw.profits[k], rv.profits[k]));
  }
  PA_ASSIGN_OR_RETURN(Shares sel, e.Mul(sl, sr));
  BertsekasState next{Shares(M), Shares(M), Matrix(M, Shares(M)), f.Zero(), f.Zero()};
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) next.owner[i][j] = f.Add(rv.owner[i][j], sel[i * M + j]);
  }
  for (int k = 0; k < M; ++k) {
    next.prices[k] = f.Add(rv.prices[k], sel[MM + 2 * k]);
    next.profits[k] = f.Add(rv.profits[k], sel[MM + 2 * k + 1]);
  }
  const Fp unassigned = Unassigned(f, next.owner);
  // Round 5: [no new assignment] and [done] (the number of unassigned robots never rises).
  PA_ASSIGN_OR_RETURN(std::vector<Shares> z,
                      EvalSmallRange(e, {f.Sub(unassigned_before, unassigned), unassigned},
                                     prep.powers(), {IndicatorTable(f, b.D, 0)}));
  const Fp no_progress = z[0][0];
  // Round 6: stall' = [no progress] (stall + forward), forward' = progress + [no progress] h.
  PA_ASSIGN_OR_RETURN(Shares dir, e.Mul({no_progress, no_progress},
                                        {f.Add(s.stall, s.forward), h}));
  next.stall = dir[0];
  next.forward = f.Add(f.Sub(f.One(), no_progress), dir[1]);
  return std::make_pair(std::move(next), z[0][1]);
}

// One Jacobi iteration with (possibly shared) epsilon; returns the new state and [done]. With
// reverse iterations on, both the forward and the reverse candidate are computed in the same
// rounds and the shared direction bit selects one.
Result<std::pair<BertsekasState, Fp>> BertsekasIteration(Ctx& c, const BertsekasShape& b,
                                                         PrepSupply& prep,
                                                         const BertsekasState& s, Fp eps) {
  const Field& f = c.f;
  const IterationInputs in = LocalInputs(c, s);
  // Each robot's best task and runner-up, and (reverse) each task's best robot and runner-up,
  // in one batch; with reverse iterations the stall test [stall + 1 < T] rides along. All pairs
  // gives one-hot runners-up (their values are inner products in round 1), the tournament gives
  // the values.
  std::vector<Shares> vectors = in.u;
  if (b.reverse) vectors.insert(vectors.end(), in.r.begin(), in.r.end());
  const Shares stall_in = b.reverse ? Shares{s.stall} : Shares{};
  const std::vector<Fp> stall_table = b.reverse ? StallTable(f, b.D, b.T) : std::vector<Fp>{};
  PA_ASSIGN_OR_RETURN(Maxima mx, FindMaxima(c.e, b.tournament, b.D, c.diff_bits, prep, vectors, true, {}, nullptr,
                                            stall_in, stall_table));
  PA_ASSIGN_OR_RETURN(BestValues v, ValuesAtBest(c, b, s, in, mx));
  PA_ASSIGN_OR_RETURN(Bids bids, PlaceBids(c, b, s, eps, in, v));
  // Each task's highest bid (ties to the lowest robot) and whether it got any; each robot's
  // highest offer (ties to the lowest task) and whether it got any.
  std::vector<Shares> rvec = bids.cols;
  Shares extra = bids.count_minus_one;
  if (b.reverse) {
    rvec.insert(rvec.end(), bids.offers.begin(), bids.offers.end());
    extra.insert(extra.end(), bids.offers_minus_one.begin(), bids.offers_minus_one.end());
  }
  Shares none;
  PA_ASSIGN_OR_RETURN(Maxima cmx, FindMaxima(c.e, b.tournament, b.D, c.diff_bits, prep, rvec, false, extra, &none));
  PA_ASSIGN_OR_RETURN(Candidates cand, NewStates(c, b, s, v, bids, cmx, none));
  if (b.reverse) return SelectDirection(c, b, prep, s, cand, in.unassigned_before, v.h);
  // Forward only: [done] = [nobody unassigned].
  PA_ASSIGN_OR_RETURN(std::vector<Shares> done,
                      EvalSmallRange(c.e, {Unassigned(f, cand.forward.owner)}, prep.powers(),
                                     {IndicatorTable(f, b.D, 0)}));
  return std::make_pair(std::move(cand.forward), done[0][0]);
}

// Open-ended mode: every epsilon phase runs until the opened done bit says every robot holds a
// task, at most max_iterations in all.
Result<Matrix> RunBertsekasOpenEnded(Ctx& c, const BertsekasShape& b, PrepSupply& prep,
                                     BertsekasState s, const std::vector<Fp>& eps_v,
                                     int* iterations) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int M = c.M;
  int it = 0;
  for (const Fp& eps : eps_v) {
    s.owner.assign(M, Shares(M, f.Zero()));
    s.forward = f.One();
    s.stall = f.Zero();
    while (true) {
      if (it >= c.p.max_iterations) {
        return Status::ResourceExhausted("iteration cap of " +
                                         std::to_string(c.p.max_iterations) + " reached");
      }
      // One iteration's material at a time: the auction may stop after any iteration.
      c.Preparing(it + 1);
      PA_RETURN_IF_ERROR(prep.Ensure(1));
      ++it;
      c.Began(it);
      PA_ASSIGN_OR_RETURN(auto step, BertsekasIteration(c, b, prep, s, eps));
      s = std::move(step.first);
      PA_ASSIGN_OR_RETURN(std::vector<Fp> done, e.Open({step.second}, "done"));
      if (done[0] == f.One()) break;
    }
  }
  *iterations = it;
  return s.owner;
}

// Fixed-iteration mode: exactly fixed_iterations iterations, no done bit opened. The phase is a
// shared one-hot vector, eps = sum_k ph_k eps_k, and once the last phase is done the state
// freezes obliviously; only [finished] is opened, at the end.
Result<Matrix> RunBertsekasFixed(Ctx& c, const BertsekasShape& b, PrepSupply& prep,
                                 BertsekasState s, const std::vector<Fp>& eps_v,
                                 int* iterations) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int M = c.M;
  const int fixed = c.p.fixed_iterations;
  const int K = static_cast<int>(eps_v.size());
  Shares ph(K, f.Zero());
  ph[0] = f.One();
  Fp finished = f.Zero();
  for (int it = 0; it < fixed; ++it) {
    c.Preparing(it + 1);
    PA_RETURN_IF_ERROR(prep.Ensure(fixed - it));
    c.Began(it + 1);
    Fp eps = f.Zero();
    for (int k = 0; k < K; ++k) eps = f.Add(eps, f.Mul(ph[k], eps_v[k]));
    PA_ASSIGN_OR_RETURN(auto step, BertsekasIteration(c, b, prep, s, eps));
    const BertsekasState& nw = step.first;
    const Fp d = step.second;
    const Fp active = f.Sub(f.One(), finished);
    const Fp not_last = f.Sub(f.One(), ph[K - 1]);
    // Round X: active * (new - old) for the whole state, adv = active * d, and not_last times
    // what a phase reset clears (owners, stall) or sets (forward = 1).
    Shares lhs, rhs;
    auto freeze = [&](const Fp& nv, const Fp& ov) {
      lhs.push_back(active);
      rhs.push_back(f.Sub(nv, ov));
    };
    for (int j = 0; j < M; ++j) freeze(nw.prices[j], s.prices[j]);
    for (int j = 0; j < M; ++j) freeze(nw.profits[j], s.profits[j]);
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < M; ++j) freeze(nw.owner[i][j], s.owner[i][j]);
    }
    freeze(nw.forward, s.forward);
    freeze(nw.stall, s.stall);
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < M; ++j) { lhs.push_back(not_last); rhs.push_back(nw.owner[i][j]); }
    }
    lhs.push_back(not_last); rhs.push_back(f.Sub(f.One(), nw.forward));
    lhs.push_back(not_last); rhs.push_back(nw.stall);
    lhs.push_back(active); rhs.push_back(d);
    PA_ASSIGN_OR_RETURN(Shares x, e.Mul(lhs, rhs));
    const size_t o_owner = 2 * M, o_fwd = 2 * M + M * M, o_reset = o_fwd + 2;
    const Fp adv = x.back();
    // Round Y: the phase reset when a non-final phase ends, advance the phase, finish.
    Shares lhs2, rhs2;
    for (size_t k = 0; k < static_cast<size_t>(M) * M + 2; ++k) {
      lhs2.push_back(adv);
      rhs2.push_back(x[o_reset + k]);
    }
    for (int k = 0; k < K; ++k) {
      lhs2.push_back(adv);
      rhs2.push_back(k == 0 ? f.Neg(ph[0]) : f.Sub(ph[k - 1], ph[k]));
    }
    lhs2.push_back(adv); rhs2.push_back(ph[K - 1]);
    PA_ASSIGN_OR_RETURN(Shares y, e.Mul(lhs2, rhs2));
    for (int j = 0; j < M; ++j) {
      s.prices[j] = f.Add(s.prices[j], x[j]);
      s.profits[j] = f.Add(s.profits[j], x[M + j]);
    }
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < M; ++j) {
        s.owner[i][j] = f.Sub(f.Add(s.owner[i][j], x[o_owner + i * M + j]), y[i * M + j]);
      }
    }
    s.forward = f.Add(f.Add(s.forward, x[o_fwd]), y[M * M]);
    s.stall = f.Sub(f.Add(s.stall, x[o_fwd + 1]), y[M * M + 1]);
    for (int k = 0; k < K; ++k) ph[k] = f.Add(ph[k], y[M * M + 2 + k]);
    finished = f.Add(finished, y.back());
  }
  PA_ASSIGN_OR_RETURN(std::vector<Fp> fin, e.Open({finished}, "finished"));
  if (fin[0] != f.One()) {
    return Status::ResourceExhausted("auction not finished within the fixed " +
                                     std::to_string(fixed) + " iterations");
  }
  *iterations = fixed;
  return s.owner;
}

}  // namespace

Result<Maxima> FindMaxima(Engine& e, bool tournament, int degree, int diff_bits,
                          PrepSupply& prep, const std::vector<Shares>& vectors, bool need_second,
                          const Shares& extra_ltz, Shares* extra_out, const Shares& sr_inputs,
                          const std::vector<Fp>& sr_table) {
  const Field& f = e.field();
  const int M = vectors.empty() ? 0 : static_cast<int>(vectors[0].size());
  Maxima out;
  if (tournament) {
    PA_ASSIGN_OR_RETURN(std::vector<ArgBest> ab,
                        TournamentTopTwo(e, vectors, Extremum::kMax, diff_bits, f.Zero(),
                                         prep.ltz(), need_second, extra_ltz, extra_out));
    for (const ArgBest& a : ab) {
      out.best_onehot.insert(out.best_onehot.end(), a.onehot.begin(), a.onehot.end());
      out.best.push_back(a.best);
      if (need_second) out.second.push_back(M >= 2 ? a.second : a.best);
    }
    if (!sr_inputs.empty()) {
      PA_ASSIGN_OR_RETURN(std::vector<Shares> sr, EvalSmallRange(e, sr_inputs, prep.powers(), {sr_table}));
      out.sr_extra = std::move(sr[0]);
    }
    return out;
  }
  PA_ASSIGN_OR_RETURN(std::vector<Shares> ranks, PairwiseRanks(e, vectors, Extremum::kMax, diff_bits,
                                                               prep.ltz(), extra_ltz, extra_out));
  std::vector<std::vector<Fp>> tables = {IndicatorTable(f, degree, M - 1)};
  if (need_second) tables.push_back(IndicatorTable(f, degree, std::max(M - 2, 0)));
  Shares sr_in = Flatten(ranks);
  const size_t n_ranks = sr_in.size();
  sr_in.insert(sr_in.end(), sr_inputs.begin(), sr_inputs.end());
  if (!sr_inputs.empty()) tables.push_back(sr_table);
  PA_ASSIGN_OR_RETURN(std::vector<Shares> ind, EvalSmallRange(e, sr_in, prep.powers(), tables));
  if (!sr_inputs.empty()) out.sr_extra.assign(ind.back().begin() + n_ranks, ind.back().end());
  for (size_t k = 0; k < tables.size(); ++k) ind[k].resize(n_ranks);
  out.best_onehot = std::move(ind[0]);
  if (need_second) out.second_onehot = M >= 2 ? std::move(ind[1]) : out.best_onehot;
  return out;
}

Result<Matrix> RunBertsekas(Ctx& c, int* iterations) {
  const Field& f = c.f;
  const int M = c.M;
  const BertsekasShape b = ShapeOf(c.tuning, M, c.p.variants.argmax);
  // c.tuning is p.bertsekas resolved for the shape, as BertsekasEpsilons resolves it.
  const std::vector<int64_t> schedule =
      c.p.epsilon_scaled.empty()
          ? EpsilonSchedule(M, c.p.ell, c.p.schedule, c.tuning.reverse_after == 0)
          : c.p.epsilon_scaled;
  // Epsilon in units of V: the schedule is in units of 1/(M+1), V = v M (M+1).
  std::vector<Fp> eps_v;
  for (int64_t x : schedule) eps_v.push_back(f.FromI128(static_cast<i128>(x) * M));
  PrepSupply prep(c.e, c.p.variants.squares, c.diff_bits, c.p.kappa, b.D, BertsekasLtzPerIter(b),
                  BertsekasPowersPerIter(b));
  PA_ASSIGN_OR_RETURN(BertsekasState s, BertsekasStart(c, b, prep));
  if (c.p.fixed_iterations == 0) {
    return RunBertsekasOpenEnded(c, b, prep, std::move(s), eps_v, iterations);
  }
  return RunBertsekasFixed(c, b, prep, std::move(s), eps_v, iterations);
}

}  // namespace privauction::internal
