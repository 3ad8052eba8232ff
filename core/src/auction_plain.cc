#include "privauction/auction_plain.h"

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdlib>
#include <random>
#include <string>
#include <utility>

#include "privauction/field.h"

// Choice of the defaults. EpsilonScheduleParams (start_divisor = 128, theta = 10) was chosen in
// session 1 with tools/schedule_study.cc for the plain forward auction: no (start_divisor,
// theta) in {1..512} x {2..32} met the target (median <= 4m and max <= 12m per 30 instances)
// on ride-share m = 15 and 20. BertsekasTuning was chosen with tools/tuning_study.cc on 30
// independent sets of 30 instances per cell (ride-share and uniform [0, 1e5], m = n = 3, 5, 7,
// 10, 15, 20, tight ell_in each), counting the (cell, set) pairs that miss the target, of 360:
//   plain forward auction                       87 misses, score 42.80 (sum of mean / m)
//   mean start, 2 sweeps, reverse_after 12       0 misses, score 24.28
//   the same without reverse 13, 25.11; without sweeps 10, 30.13; without the mean start 6,
//   27.43; the mean start alone 45, 31.97. Three sweeps save little more (23.66 to 23.94);
//   reverse_after 4 or 6 switches too early (up to 3 misses); 16 gives the same as 12.
// Below M = 8 square instances hardly ever stall for 12 forward iterations, so reverse
// iterations there only double the traffic and add two rounds per iteration; below M = 5 a
// sweep (about the rounds of one iteration) saves less than one iteration. Hence the shape
// rule of ResolveTuning (auto: 0 misses, score 24.75). With reverse iterations the schedule
// grid still prefers (128, 10): (128, 12) and (256, 10) score 24.00 and 23.50 but miss 2 and 3
// times. Median / 99th percentile / max iterations over the 900 instances per cell, auto:
//   ride-share m = 3..20:  4/6/8 4/15/26 8/33/56 19/62/84 38/109/135 62/171/224
//   uniform    m = 3..20:  5/15/15 10/22/32 11/31/46 19/48/62 29/71/107 41/101/122
// (plain forward: ride-share 4/16/31 ... 120/299/431, uniform 10/18/34 ... 53/139/165).
// Issue 24 (forward iterations only below M = 12 on square shapes: kSquareReverseFromM): the
// reverse half doubles an iteration's bytes and saves almost no iterations there; and forward
// iterations alone prefer a smaller first epsilon. Mean iterations over the 900 instances per
// cell, tight ell_in, forward only, start divisor 128 -> 512 (theta 10):
//   ride-share m = 5, 7, 8, 10, 11:  5.3 -> 4.9, 9.5 -> 8.9, 13.2 -> 12.2, 23.2 -> 19.7, 27.5 -> 23.8
//   uniform    m = 5, 7, 8, 10, 11:  9.6 -> 9.3, 13.0 -> 12.6, 14.7 -> 14.1, 20.8 -> 16.9, 23.4 -> 18.8
// and at ell_in = 16 (ride-share values need 9 bits) ride-share 10: 99.6 -> 74.5. 256 and 384
// are within a few per cent; 1024 is worse at m = 10. With reverse iterations (M >= 12) 512 makes
// the ride-share tail worse (m = 12: max 102 -> 219), so 128 stays there (kAuto).
// Rectangular shapes (n != m) fight price wars among their identical padding rows or columns;
// reverse iterations halve their iteration counts (doc/experiments.md), hence auto turns them
// on for n != m at every size.

namespace privauction {
namespace {

using Matrix = std::vector<std::vector<int64_t>>;
using I128Matrix = std::vector<std::vector<i128>>;

Status CapReached(int max_iterations) {
  return Status::ResourceExhausted("iteration cap of " + std::to_string(max_iterations) +
                                   " reached");
}

Status CheckMaxIterations(int max_iterations) {
  if (max_iterations < 1) {
    return Status::InvalidArgument("max_iterations must be at least 1, got " +
                                   std::to_string(max_iterations));
  }
  return Status::Ok();
}

// Scaled M x M matrix: padded[i][j] * factor.
I128Matrix Scale(const Matrix& padded, i128 factor) {
  const size_t M = padded.size();
  I128Matrix V(M, std::vector<i128>(M));
  for (size_t i = 0; i < M; ++i) {
    for (size_t j = 0; j < M; ++j) {
      V[i][j] = static_cast<i128>(padded[i][j]) * factor;
    }
  }
  return V;
}

// First (lowest) index with the largest u[j] = V[j] - p[j], the largest value w1 and the largest
// value w2 over j != j* (M = 1: w2 = w1).
struct Top2 {
  int j = 0;
  i128 w1 = 0;
  i128 w2 = 0;
};

Top2 TopTwo(const std::vector<i128>& row, const std::vector<i128>& p) {
  const int M = static_cast<int>(row.size());
  Top2 t;
  t.j = 0;
  t.w1 = row[0] - p[0];
  bool have_w2 = false;
  for (int j = 1; j < M; ++j) {
    const i128 u = row[j] - p[j];
    if (u > t.w1) {
      t.w2 = t.w1;
      have_w2 = true;
      t.w1 = u;
      t.j = j;
    } else if (!have_w2 || u > t.w2) {
      t.w2 = u;
      have_w2 = true;
    }
  }
  if (!have_w2) t.w2 = t.w1;
  return t;
}

// For every target 0..targets-1, the source with the highest value among those aiming at it
// (target[s], -1 for none), ties to the lowest source index; -1 where no source aims.
std::vector<int> HighestPerTarget(const std::vector<int>& target, const std::vector<i128>& value,
                                  int targets) {
  std::vector<int> best(static_cast<size_t>(targets), -1);
  for (size_t s = 0; s < target.size(); ++s) {
    const int t = target[s];
    if (t >= 0 && (best[t] < 0 || value[s] > value[best[t]])) best[t] = static_cast<int>(s);
  }
  return best;
}

std::vector<int> RealAssignment(const std::vector<int>& task_of, int n, int m) {
  std::vector<int> out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const int j = task_of[static_cast<size_t>(i)];
    out[static_cast<size_t>(i)] = (j >= 0 && j < m) ? j : -1;
  }
  return out;
}

// The bertsekas auction (doc/auction.md, "bertsekas"), in exactly the order of decisions of the
// MPC implementation. Values are scaled by S = M (M + 1), so that the column means of the start
// prices are integers, and every epsilon of the schedule (in units of 1/(M+1)) is multiplied by
// M. State: prices p (per task), profits pi (per robot), the owner of every task, and in every
// phase the direction (forward or reverse) and a count of forward iterations without progress.
//
// Why the answer is an exact optimum. Invariant, from the end of the first iteration of a phase
// on (that iteration is forward and every robot bids in it, so every profit is then set):
//   (CS) pi[i] + p[j] >= V[i][j] - eps for all i, j, with equality when i owns j.
// - Forward: an unassigned robot i bids for its best task j* with V[i][j*] - w2 + eps, w2 its
//   best utility V - p over the other tasks. A winner sets pi[i] = w2 - eps (equality on j*, and
//   >= V - p - eps elsewhere), a loser pi[i] = w1, its best utility. Prices only rise.
// - Reverse: an unowned task j offers its best robot i* (best by V[.][j] - pi) the profit
//   V[i*][j] - b2 + eps, b2 the runner-up of V[.][j] - pi. A robot takes its best offer; the task
//   then has price b2 - eps, which is >= V[i][j] - pi[i] - eps for every other robot i, and the
//   robot's profit only rose. Profits only rise; the robot's old task becomes unowned.
// - The final phase ends with everyone assigned and eps = M, i.e. 1/(M+1) original units: a
//   perfect matching satisfying (CS) is within M * M < S of the optimum in scaled units, and the
//   values are integers times S, so it is an exact optimum.
// Termination. The number of assigned robots never falls. While it does not rise the direction
// stays fixed except for one switch to reverse (after `reverse_after` forward iterations), and
// a run of forward (or reverse) iterations without a new assignment is finite by the usual
// auction argument (prices of owned tasks, or profits of assigned robots, cannot rise without
// bound while some task is unowned and some robot unassigned). Each rise switches back to
// forward. The earlier phases and the start prices only shape the prices; any prices are a valid
// start for the final phase.
// Bounds with forward iterations only (reverse_after = 0; BertsekasCompareBits with
// kBertsekasForwardHeadroomBits). Let W = 2^L, L = ell_in + ceil(log2(S)): every scaled value
// difference is below W. Let e be the largest epsilon in V units (eps_max M < 2^E, E the eps term
// of BertsekasCompareBits). Prices never differ by W + e or more:
// - start prices: zero; column means (each within [min V, max V]); after a sweep, p_j = the
//   runner-up of V[.][j] - pi. Of the best and the runner-up robot of column j, one, i', is not
//   the best of column k, so p_j <= V[i'][j] - pi[i'] and p_k >= V[i'][k] - pi[i'], hence
//   p_j - p_k <= V[i'][j] - V[i'][k] < W;
// - a forward bid for j is V[i][j] - w2 + eps <= V[i][j] - V[i][z] + p_z + eps for every z != j,
//   so the new p_j - p_z < W + e; prices only rise, so p_j - p_z only falls until p_j rises again.
// Every compared difference is then below 2 W + 2 e <= 2^(max(L, E) + 2) = 2^(bits - 1):
// utilities within a row differ by less than W + (W + e); a column of bids (a non-bid counts as
// the price) lies in [p_j, p_j + (w1 - w2) + e] with w1 - w2 < 2 W + e; in a sweep, profits
// pi_i = max_j (V[i][j] - p_j) differ by less than W (pi_i - pi_k <= V[i][j_i] - V[k][j_i]), so a
// column of V - pi spreads less than 2 W. CheckSpreads checks each (the counts compared beside
// them are at most M). With reverse iterations prices also fall, and the absolute bound
// (every term below 2^(bits - 2)) is kept.
class BertsekasRun {
 public:
  BertsekasRun(const Matrix& values, int ell_in, int64_t eps_max, const BertsekasTuning& tuning)
      : tuning_(tuning) {
    n_ = static_cast<int>(values.size());
    m_ = static_cast<int>(values[0].size());
    const Matrix padded = PadToSquare(values, &M_);
    const i128 S = static_cast<i128>(M_) * (M_ + 1);
    V_ = Scale(padded, S);
    forward_only_ = tuning_.reverse_after == 0;
    const int bits = BertsekasCompareBits(ell_in, M_, eps_max, forward_only_);
    // With reverse iterations, compared differences have two terms of at most limit_ each;
    // forward only, every compared difference is below limit_ (the proof above).
    limit_ = static_cast<i128>(1) << (bits - (forward_only_ ? 1 : 2));
    price_.assign(M_, 0);
    profit_.assign(M_, 0);
    owner_.assign(M_, -1);
    task_of_.assign(M_, -1);
  }

  // Start prices: the column means (sum_i v[i][j] (M+1), exact), then the sweeps.
  Status StartPrices() {
    if (tuning_.mean_start) {
      for (int j = 0; j < M_; ++j) {
        i128 sum = 0;
        for (int i = 0; i < M_; ++i) sum += V_[i][j];
        price_[j] = sum / M_;  // exact: every entry is a multiple of M
      }
    }
    for (int k = 0; k < tuning_.start_sweeps; ++k) {
      PA_RETURN_IF_ERROR(CheckCompared(true, false));
      for (int i = 0; i < M_; ++i) profit_[i] = RowTopTwo(i).w1;
      PA_RETURN_IF_ERROR(CheckCompared(false, true));
      for (int j = 0; j < M_; ++j) price_[j] = ColumnTopTwo(j).w2;
    }
    return CheckCompared(false, false);
  }

  Result<PlainAuctionResult> Run(const std::vector<int64_t>& eps_list, int max_iterations) {
    PA_RETURN_IF_ERROR(StartPrices());
    PlainAuctionResult result;
    const bool reverse_on = tuning_.reverse_after > 0;
    for (const int64_t eps_scaled : eps_list) {
      const i128 eps = static_cast<i128>(eps_scaled) * M_;
      std::fill(owner_.begin(), owner_.end(), -1);
      std::fill(task_of_.begin(), task_of_.end(), -1);
      bool forward = true;
      int stall = 0;
      int assigned = 0;
      int phase_iters = 0;
      while (assigned < M_) {
        if (result.iterations >= max_iterations) return CapReached(max_iterations);
        ++result.iterations;
        ++phase_iters;
        const int before = assigned;
        PA_RETURN_IF_ERROR(CheckCompared(true, reverse_on));
        if (forward) {
          PA_RETURN_IF_ERROR(ForwardIteration(eps));
        } else {
          PA_RETURN_IF_ERROR(ReverseIteration(eps));
          ++result.reverse_iterations;
        }
        assigned = 0;
        for (int i = 0; i < M_; ++i) assigned += task_of_[i] >= 0;
        if (reverse_on) {
          const bool progress = assigned > before;
          const bool stay_forward = forward && stall + 1 < tuning_.reverse_after;
          stall = progress ? 0 : stall + (forward ? 1 : 0);
          forward = progress || stay_forward;
        }
      }
      result.phase_iterations.push_back(phase_iters);
    }
    result.assignment = RealAssignment(task_of_, n_, m_);
    return result;
  }

 private:
  // Every value the MPC run compares must stay inside its comparison range.
  Status Check(i128 x, i128* out = nullptr) const {
    if (x >= limit_ || x < -limit_) {
      return Status::Internal("a bertsekas value left the comparison range");
    }
    if (out != nullptr) *out = x;
    return Status::Ok();
  }

  // Robot i's best task by V[i][j] - p[j] (ties to the lowest index) and the runner-up.
  Top2 RowTopTwo(int i) const { return TopTwo(V_[i], price_); }

  // Task j's best robot by V[i][j] - profit[i] (ties to the lowest index) and the runner-up.
  Top2 ColumnTopTwo(int j) const {
    std::vector<i128> col(M_);
    for (int i = 0; i < M_; ++i) col[i] = V_[i][j];
    return TopTwo(col, profit_);
  }

  // The MPC run compares every utility V - p (and with reverse iterations every V - profit) in
  // every iteration, whoever bids: all of them must be in range.
  Status CheckCompared(bool rows, bool columns) const {
    if (forward_only_) return CheckSpreads(rows, columns);
    for (int i = 0; i < M_; ++i) {
      for (int j = 0; j < M_; ++j) {
        if (rows) PA_RETURN_IF_ERROR(Check(V_[i][j] - price_[j]));
        if (columns) PA_RETURN_IF_ERROR(Check(V_[i][j] - profit_[i]));
      }
      PA_RETURN_IF_ERROR(Check(price_[i]));
      PA_RETURN_IF_ERROR(Check(profit_[i]));
    }
    return Status::Ok();
  }

  // Forward only: the spread of every row of V - p and (columns) of every column of V - profit.
  Status CheckSpreads(bool rows, bool columns) const {
    std::vector<i128> v(M_);
    for (int k = 0; k < M_; ++k) {
      if (rows) {
        for (int j = 0; j < M_; ++j) v[j] = V_[k][j] - price_[j];
        PA_RETURN_IF_ERROR(CheckSpread(v));
      }
      if (columns) {
        for (int i = 0; i < M_; ++i) v[i] = V_[i][k] - profit_[i];
        PA_RETURN_IF_ERROR(CheckSpread(v));
      }
    }
    return Status::Ok();
  }
  Status CheckSpread(const std::vector<i128>& v) const {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return Check(*hi - *lo);
  }

  Status ForwardIteration(i128 eps) {
    std::vector<int> bid_task(M_, -1);
    std::vector<i128> bid(M_), w1(M_), w2(M_);
    for (int i = 0; i < M_; ++i) {
      if (task_of_[i] >= 0) continue;
      const Top2 t = RowTopTwo(i);
      bid_task[i] = t.j;
      w1[i] = t.w1;
      w2[i] = t.w2;
      bid[i] = V_[i][t.j] - t.w2 + eps;
      if (!forward_only_) PA_RETURN_IF_ERROR(Check(bid[i]));
    }
    if (forward_only_) {  // every task compares its column of bids (a non-bid is the price)
      std::vector<i128> col(M_);
      for (int j = 0; j < M_; ++j) {
        for (int i = 0; i < M_; ++i) col[i] = bid_task[i] == j ? bid[i] : price_[j];
        PA_RETURN_IF_ERROR(CheckSpread(col));
      }
    }
    // Per task, the highest bid wins, ties to the lowest robot index.
    const std::vector<int> winner = HighestPerTarget(bid_task, bid, M_);
    for (int i = 0; i < M_; ++i) {
      if (bid_task[i] >= 0) profit_[i] = w1[i];  // losers; winners below
    }
    for (int j = 0; j < M_; ++j) {
      const int w = winner[j];
      if (w < 0) continue;
      price_[j] = bid[w];
      if (owner_[j] >= 0) task_of_[owner_[j]] = -1;
      owner_[j] = w;
      task_of_[w] = j;
      profit_[w] = w2[w] - eps;
    }
    return Status::Ok();
  }

  Status ReverseIteration(i128 eps) {
    std::vector<int> offer_robot(M_, -1);
    std::vector<i128> offer(M_), b2(M_);
    for (int j = 0; j < M_; ++j) {
      if (owner_[j] >= 0) continue;
      const Top2 t = ColumnTopTwo(j);
      offer_robot[j] = t.j;
      b2[j] = t.w2;
      PA_RETURN_IF_ERROR(Check(V_[t.j][j] - t.w2 + eps, &offer[j]));
    }
    // Per robot, the highest offer wins, ties to the lowest task index.
    const std::vector<int> accepted = HighestPerTarget(offer_robot, offer, M_);
    for (int i = 0; i < M_; ++i) {
      const int j = accepted[i];
      if (j < 0) continue;
      profit_[i] = offer[j];
      price_[j] = b2[j] - eps;
      if (task_of_[i] >= 0) owner_[task_of_[i]] = -1;
      task_of_[i] = j;
      owner_[j] = i;
    }
    return Status::Ok();
  }

  BertsekasTuning tuning_;
  bool forward_only_ = false;
  int n_ = 0, m_ = 0, M_ = 0;
  I128Matrix V_;
  i128 limit_ = 0;
  std::vector<i128> price_, profit_;
  std::vector<int> owner_, task_of_;
};

// The rectangular auction (doc/auction.md, "Rectangular shapes"), in exactly the order of
// decisions of the MPC implementation: for n != m the smaller side bids (robots when n < m,
// tasks when n > m) for the larger side's items. Values are scaled by S = R + 1, so eps = 1 is
// 1/(R+1) original units. No padding, no dummy bidders, no start prices.
//
// 1. The quick phase: the plain Jacobi forward auction from equal (zero) prices with eps = 1,
//    at most kRectangularQuickIterations iterations. Most instances end here.
// 2. Otherwise (a price war: bidders with near-equal rows fighting over fewer good items, whose
//    length grows with the value range), epsilon scaling after Bertsekas and Castanon ("A
//    forward/reverse auction algorithm for asymmetric assignment problems", 1992): forward
//    phases over RectangularSchedule(ell_in, R), each from the prices the last one left and
//    with every bidder unassigned, then the reverse clean-up at eps = 1: lambda = the least
//    price of an owned item, profits pi_r = V[r][item] - p_item, and while some unowned item has
//    a price above lambda, every such item j looks for its best bidder r* (by V[r][j] - pi_r,
//    runner-up omega): if V[r*][j] - pi_r* <= lambda + eps it drops its price to lambda; else it
//    offers r* the price max(lambda, omega - eps). Each bidder takes its best offer (ties to the
//    lowest item) and lets its old item go.
//
// Why the answer is an exact optimum (Bertsekas, "Linear Network Optimization", 1991, the
// asymmetric assignment problem). It suffices that every bidder is assigned, the assignment
// satisfies eps-complementary slackness (pi_r + p_j >= V[r][j] - eps for all r, j, with equality
// on assigned pairs), and every unowned item has a price <= lambda <= every owned item's price:
// then it is within R eps < 1 original unit of the best assignment of all bidders, so it is
// optimal for the integer values (and for the padded problem, a padded robot or task being worth
// 0 to everyone).
// - Quick phase: an item that ever received a bid stays owned, so every unowned item still has
//   the start price 0, the least price.
// - Clean-up: an offer's price max(lambda, omega - eps) is at most the item's old price (by eps-CS
//   omega - eps <= p_j, and p_j > lambda) and at least lambda; the receiving bidder's profit
//   rises by at least eps, so eps-CS holds for it on every item, and for every other bidder on
//   this item omega <= price + eps. A dropped item has V[r][j] - pi_r <= lambda + eps for all r.
//   Owned prices stay >= lambda, unowned ones end <= lambda. Profits only rise and are bounded,
//   so the clean-up ends.
// Bounds. Let W = 2^ell_in S (every scaled value difference is below W) and eps_max the largest
// epsilon. A forward bid for j is V[r][j] - w2 + eps <= V[r][j] - V[r][z] + p_z + eps for every
// z != j, so max p - min p <= D = W + eps_max at all times (the least price never falls: the
// clean-up sets prices >= lambda >= min p). Every compared difference (utilities, bids and
// non-bids, lambda against prices, offers against profits) is then below 3 W + eps_max + 1 <
// 2^(RectangularCompareBits - 1); CheckDiff checks each. Absolute prices grow by at most D per
// phase, far inside the field.
class RectangularRun {
 public:
  RectangularRun(const Matrix& values, int ell_in) : ell_in_(ell_in) {
    n_ = static_cast<int>(values.size());
    m_ = static_cast<int>(values[0].size());
    transposed_ = n_ > m_;
    R_ = std::min(n_, m_);
    C_ = std::max(n_, m_);
    const i128 S = static_cast<i128>(R_) + 1;
    V_.assign(R_, std::vector<i128>(C_));
    for (int r = 0; r < R_; ++r) {
      for (int c = 0; c < C_; ++c) {
        V_[r][c] = static_cast<i128>(transposed_ ? values[c][r] : values[r][c]) * S;
      }
    }
    limit_ = static_cast<i128>(1) << (RectangularCompareBits(ell_in, R_) - 1);
    price_.assign(C_, 0);
    owner_.assign(C_, -1);
    item_of_.assign(R_, -1);
  }

  // quick_cap: iterations of the quick phase before epsilon scaling takes over (0: the quick
  // phase runs until done, as the fixed-iteration mode does).
  Result<PlainAuctionResult> Run(int max_iterations, int quick_cap) {
    PlainAuctionResult result;
    int phase_start = 0;
    while (!AllAssigned() && (quick_cap == 0 || result.iterations < quick_cap)) {
      if (result.iterations >= max_iterations) return CapReached(max_iterations);
      ++result.iterations;
      PA_RETURN_IF_ERROR(ForwardIteration(1));
    }
    result.phase_iterations.push_back(result.iterations);
    if (!AllAssigned()) {
      for (int64_t eps : RectangularSchedule(ell_in_, R_)) {
        owner_.assign(C_, -1);
        item_of_.assign(R_, -1);
        phase_start = result.iterations;
        while (!AllAssigned()) {
          if (result.iterations >= max_iterations) return CapReached(max_iterations);
          ++result.iterations;
          PA_RETURN_IF_ERROR(ForwardIteration(eps));
        }
        result.phase_iterations.push_back(result.iterations - phase_start);
      }
      phase_start = result.iterations;
      PA_RETURN_IF_ERROR(StartCleanUp());
      while (true) {
        if (result.iterations >= max_iterations) return CapReached(max_iterations);
        ++result.iterations;
        ++result.reverse_iterations;
        bool done = false;
        PA_RETURN_IF_ERROR(CleanUpIteration(1, &done));
        if (done) break;
      }
      result.phase_iterations.push_back(result.iterations - phase_start);
    }
    if (!transposed_) {
      result.assignment = RealAssignment(item_of_, n_, m_);
    } else {
      result.assignment = RealAssignment(owner_, n_, m_);  // robot i is item i; its owner a task
    }
    return result;
  }

 private:
  bool AllAssigned() const {
    for (int r = 0; r < R_; ++r) {
      if (item_of_[r] < 0) return false;
    }
    return true;
  }

  // Every difference the secure auction compares goes through here.
  Status CheckDiff(i128 x) const {
    if (x >= limit_ || x < -limit_) {
      return Status::Internal("a rectangular auction difference left the comparison range");
    }
    return Status::Ok();
  }
  // Every pair of v: the largest difference is max - min.
  Status CheckAll(const std::vector<i128>& v) const {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return CheckDiff(*hi - *lo);
  }

  // Every bidder's utilities are compared in every iteration, whoever bids; every item compares
  // its bids with its price (a non-bid counts as the price).
  Status ForwardIteration(i128 eps) {
    std::vector<int> bid_item(R_, -1);
    std::vector<i128> bid(R_);
    std::vector<i128> u(C_);
    for (int r = 0; r < R_; ++r) {
      for (int c = 0; c < C_; ++c) u[c] = V_[r][c] - price_[c];
      PA_RETURN_IF_ERROR(CheckAll(u));
      if (item_of_[r] >= 0) continue;
      const Top2 t = TopTwo(V_[r], price_);
      bid_item[r] = t.j;
      bid[r] = V_[r][t.j] - t.w2 + eps;
    }
    for (int c = 0; c < C_; ++c) {
      std::vector<i128> col(R_);
      for (int r = 0; r < R_; ++r) col[r] = bid_item[r] == c ? bid[r] : price_[c];
      PA_RETURN_IF_ERROR(CheckAll(col));
    }
    const std::vector<int> winner = HighestPerTarget(bid_item, bid, C_);
    for (int c = 0; c < C_; ++c) {
      const int w = winner[c];
      if (w < 0) continue;
      price_[c] = bid[w];
      if (owner_[c] >= 0) item_of_[owner_[c]] = -1;
      owner_[c] = w;
      item_of_[w] = c;
    }
    return Status::Ok();
  }

  // lambda: the least owned price (an unowned item counts as its price + W + eps_max + 1, above
  // every owned price), and every bidder's profit.
  Status StartCleanUp() {
    const i128 big = RectangularUnownedPenalty(ell_in_, R_);
    std::vector<i128> key(C_);
    for (int c = 0; c < C_; ++c) key[c] = price_[c] + (owner_[c] >= 0 ? 0 : big);
    PA_RETURN_IF_ERROR(CheckAll(key));
    lambda_ = *std::min_element(key.begin(), key.end());
    profit_.assign(R_, 0);
    for (int r = 0; r < R_; ++r) profit_[r] = V_[r][item_of_[r]] - price_[item_of_[r]];
    return Status::Ok();
  }

  // One clean-up iteration; *done when no unowned item is priced above lambda (then nothing
  // else of the iteration happens).
  Status CleanUpIteration(i128 eps, bool* done) {
    std::vector<int> bidding(C_, 0);
    std::vector<i128> beta(C_), omega(C_);
    std::vector<int> best(C_);
    std::vector<i128> col(R_);
    const std::vector<i128> none(R_, 0);
    int count = 0;
    for (int c = 0; c < C_; ++c) {
      PA_RETURN_IF_ERROR(CheckDiff(lambda_ - price_[c]));
      for (int r = 0; r < R_; ++r) col[r] = V_[r][c] - profit_[r];
      PA_RETURN_IF_ERROR(CheckAll(col));
      const Top2 t = TopTwo(col, none);
      best[c] = t.j;
      beta[c] = t.w1;
      omega[c] = t.w2;
      bidding[c] = owner_[c] < 0 && price_[c] > lambda_;
      count += bidding[c];
    }
    for (int c = 0; c < C_; ++c) {  // compared before [done] is known
      PA_RETURN_IF_ERROR(CheckDiff(lambda_ + eps - beta[c]));
      PA_RETURN_IF_ERROR(CheckDiff(lambda_ - omega[c] + eps));
    }
    *done = count == 0;
    if (*done) return Status::Ok();
    std::vector<int> offer_to(C_, -1);
    std::vector<i128> offer_price(C_), value(C_);
    for (int c = 0; c < C_; ++c) {
      if (!bidding[c]) continue;
      if (beta[c] <= lambda_ + eps) {
        price_[c] = lambda_;  // drops out
        continue;
      }
      offer_to[c] = best[c];
      offer_price[c] = std::max(lambda_, omega[c] - eps);
      value[c] = V_[best[c]][c] - offer_price[c];
    }
    std::vector<i128> row(C_);
    for (int r = 0; r < R_; ++r) {
      for (int c = 0; c < C_; ++c) row[c] = offer_to[c] == r ? value[c] : profit_[r];
      PA_RETURN_IF_ERROR(CheckAll(row));
    }
    const std::vector<int> accepted = HighestPerTarget(offer_to, value, R_);
    for (int r = 0; r < R_; ++r) {
      const int c = accepted[r];
      if (c < 0) continue;
      owner_[item_of_[r]] = -1;
      item_of_[r] = c;
      owner_[c] = r;
      price_[c] = offer_price[c];
      profit_[r] = value[c];
    }
    return Status::Ok();
  }

  int ell_in_ = 0;
  int n_ = 0, m_ = 0, R_ = 0, C_ = 0;
  bool transposed_ = false;
  I128Matrix V_;  // R x C, scaled
  i128 limit_ = 0;
  i128 lambda_ = 0;
  std::vector<i128> price_, profit_;
  std::vector<int> owner_, item_of_;
};

Result<PlainAuctionResult> RunBertsekas(const Matrix& values, int ell_in,
                                        const std::vector<int64_t>& eps_list, int max_iterations,
                                        const BertsekasTuning& tuning) {
  const int n = static_cast<int>(values.size());
  const int m = static_cast<int>(values[0].size());
  const BertsekasTuning resolved = ResolveTuning(tuning, n, m);
  if (resolved.rectangular == 1) {
    return RectangularRun(values, ell_in).Run(max_iterations, kRectangularQuickIterations);
  }
  BertsekasRun run(values, ell_in, *std::max_element(eps_list.begin(), eps_list.end()),
                   resolved);
  return run.Run(eps_list, max_iterations);
}

}  // namespace

Status ValidateScheduleParams(const EpsilonScheduleParams& p) {
  if (p.start_divisor < 1 && p.start_divisor != EpsilonScheduleParams::kAuto) {
    return Status::InvalidArgument(
        "epsilon schedule start_divisor must be at least 1 (or 0: auto), got " +
        std::to_string(p.start_divisor));
  }
  if (p.theta < 2) {
    return Status::InvalidArgument("epsilon schedule theta must be at least 2, got " +
                                   std::to_string(p.theta));
  }
  return Status::Ok();
}

std::vector<int64_t> EpsilonSchedule(int M, int ell_in, const EpsilonScheduleParams& p,
                                     bool forward_only) {
  M = std::max(M, 1);
  ell_in = std::clamp(ell_in, 2, 62);
  const int64_t d = p.start_divisor != EpsilonScheduleParams::kAuto ? p.start_divisor
                    : forward_only                                  ? kForwardStartDivisor
                                                                    : kReverseStartDivisor;
  const i128 divisor = std::max<int64_t>(d, 1);
  const int64_t theta = std::max<int64_t>(p.theta, 2);
  const i128 numerator = (static_cast<i128>(1) << ell_in) * (static_cast<i128>(M) + 1);
  i128 start = (numerator + divisor - 1) / divisor;
  start = std::clamp<i128>(start, 1, kMaxScheduleEpsilon);
  std::vector<int64_t> eps;
  int64_t e = static_cast<int64_t>(start);
  eps.push_back(e);
  while (e > 1) {
    e = std::max<int64_t>(1, e / theta);
    eps.push_back(e);
  }
  return eps;
}

Status ValidateAuctionInput(const std::vector<std::vector<int64_t>>& values, int ell_in) {
  if (ell_in < 2 || ell_in > 62) {
    return Status::InvalidArgument("ell_in must be in [2, 62], got " + std::to_string(ell_in));
  }
  if (values.empty()) return Status::InvalidArgument("no robots: n must be at least 1");
  const size_t m = values[0].size();
  if (m == 0) return Status::InvalidArgument("no tasks: m must be at least 1");
  const int64_t hi = int64_t{1} << (ell_in - 1);  // values must be in [-hi, hi)
  for (size_t i = 0; i < values.size(); ++i) {
    if (values[i].size() != m) {
      return Status::InvalidArgument("row " + std::to_string(i) + " has " +
                                     std::to_string(values[i].size()) + " values, expected " +
                                     std::to_string(m));
    }
    for (size_t j = 0; j < m; ++j) {
      const int64_t v = values[i][j];
      if (v < -hi || v >= hi) {
        return Status::InvalidArgument("value at row " + std::to_string(i) + ", task " +
                                       std::to_string(j) + " is outside the signed " +
                                       std::to_string(ell_in) + "-bit range");
      }
    }
  }
  return Status::Ok();
}

std::vector<std::vector<int64_t>> PadToSquare(const std::vector<std::vector<int64_t>>& values,
                                              int* M) {
  const size_t n = values.size();
  const size_t m = values.empty() ? 0 : values[0].size();
  const size_t size = std::max(n, m);
  if (M != nullptr) *M = static_cast<int>(size);
  Matrix padded(size, std::vector<int64_t>(size, 0));
  for (size_t i = 0; i < n; ++i) {
    const size_t len = std::min(values[i].size(), m);
    std::copy(values[i].begin(), values[i].begin() + static_cast<std::ptrdiff_t>(len),
              padded[i].begin());
  }
  return padded;
}

Status ValidateBertsekasTuning(const BertsekasTuning& t) {
  if (t.start_sweeps != BertsekasTuning::kAuto && (t.start_sweeps < 0 || t.start_sweeps > 8)) {
    return Status::InvalidArgument("start_sweeps must be in [0, 8] (or auto), got " +
                                   std::to_string(t.start_sweeps));
  }
  if (t.rectangular != BertsekasTuning::kAuto && t.rectangular != 0 && t.rectangular != 1) {
    return Status::InvalidArgument("rectangular must be 0, 1 (or auto), got " +
                                   std::to_string(t.rectangular));
  }
  if (t.reverse_after != BertsekasTuning::kAuto &&
      (t.reverse_after < 0 || t.reverse_after > 64)) {
    return Status::InvalidArgument("reverse_after must be in [0, 64] (or auto), got " +
                                   std::to_string(t.reverse_after));
  }
  return Status::Ok();
}

bool NearSquareShape(int n, int m) {
  const int M = std::max(n, m);
  return std::abs(n - m) == 1 && M >= 6 && M < kSquareReverseFromM;
}

BertsekasTuning ResolveTuning(const BertsekasTuning& t, int n, int m) {
  const int M = std::max(n, m);
  const bool padded_wide = n != m && !NearSquareShape(n, m);
  BertsekasTuning r = t;
  if (r.rectangular == BertsekasTuning::kAuto) r.rectangular = padded_wide ? 1 : 0;
  if (n == m) r.rectangular = 0;  // nothing to pad: the square auction
  if (r.rectangular == 1) {  // one forward phase from equal prices (RectangularRun)
    r.mean_start = false;
    r.start_sweeps = 0;
    r.reverse_after = 0;
    return r;
  }
  if (r.start_sweeps == BertsekasTuning::kAuto) r.start_sweeps = M >= 5 ? 2 : 0;
  if (r.reverse_after == BertsekasTuning::kAuto) {
    r.reverse_after = (padded_wide || M >= kSquareReverseFromM) ? 12 : 0;
  }
  return r;
}

std::string BertsekasTuningText(const BertsekasTuning& t) {
  return std::string("mean_start=") + (t.mean_start ? "1" : "0") +
         ",start_sweeps=" + std::to_string(t.start_sweeps) +
         ",reverse_after=" + std::to_string(t.reverse_after) +
         ",rectangular=" + std::to_string(t.rectangular);
}

namespace {
// ceil(log2(x)), 0 for x <= 1.
int CeilLog2(uint64_t x) { return x <= 1 ? 0 : static_cast<int>(std::bit_width(x - 1)); }
}  // namespace

int BertsekasCompareBits(int ell_in, int M, int64_t eps_max, bool forward_only) {
  const uint64_t m = static_cast<uint64_t>(std::max(M, 1));
  const int values = ell_in + CeilLog2(m * (m + 1));
  const int eps = CeilLog2(static_cast<uint64_t>(std::max<int64_t>(eps_max, 1))) + CeilLog2(m) +
                  CeilLog2(m + 1);
  return std::max(values, eps) +
         (forward_only ? kBertsekasForwardHeadroomBits : kBertsekasHeadroomBits);
}

int RectangularCompareBits(int ell_in, int R) {
  return ell_in + CeilLog2(static_cast<uint64_t>(std::max(R, 1)) + 1) + 3;
}

std::vector<int64_t> RectangularSchedule(int ell_in, int R) {
  ell_in = std::clamp(ell_in, 2, 62);
  R = std::max(R, 1);
  const i128 W = (static_cast<i128>(1) << ell_in) * (static_cast<i128>(R) + 1);
  const i128 start = std::clamp<i128>((W + kRectangularStartDivisor - 1) / kRectangularStartDivisor,
                                      1, kMaxScheduleEpsilon);
  std::vector<int64_t> eps;
  for (int64_t e = static_cast<int64_t>(start);; e = std::max<int64_t>(1, e / kRectangularTheta)) {
    eps.push_back(e);
    if (e == 1) break;
  }
  return eps;
}

i128 RectangularUnownedPenalty(int ell_in, int R) {
  ell_in = std::clamp(ell_in, 2, 62);
  R = std::max(R, 1);
  return (static_cast<i128>(1) << ell_in) * (static_cast<i128>(R) + 1) +
         RectangularSchedule(ell_in, R).front() + 1;
}

Result<PlainAuctionResult> PlainRectangularOnePhase(const std::vector<std::vector<int64_t>>& values,
                                                    int ell_in, int max_iterations) {
  PA_RETURN_IF_ERROR(ValidateAuctionInput(values, ell_in));
  PA_RETURN_IF_ERROR(CheckMaxIterations(max_iterations));
  if (values.size() == values[0].size()) {
    return Status::InvalidArgument("the rectangular auction needs n != m");
  }
  return RectangularRun(values, ell_in).Run(max_iterations, 0);
}

Result<PlainAuctionResult> PlainBertsekas(const std::vector<std::vector<int64_t>>& values,
                                          int ell_in, const EpsilonScheduleParams& schedule,
                                          int max_iterations, const BertsekasTuning& tuning) {
  PA_RETURN_IF_ERROR(ValidateAuctionInput(values, ell_in));
  PA_RETURN_IF_ERROR(ValidateScheduleParams(schedule));
  PA_RETURN_IF_ERROR(ValidateBertsekasTuning(tuning));
  PA_RETURN_IF_ERROR(CheckMaxIterations(max_iterations));
  const int n = static_cast<int>(values.size());
  const int m = static_cast<int>(values[0].size());
  const bool forward_only = ResolveTuning(tuning, n, m).reverse_after == 0;
  return RunBertsekas(values, ell_in, EpsilonSchedule(std::max(n, m), ell_in, schedule,
                                                      forward_only),
                      max_iterations, tuning);
}

Result<PlainAuctionResult> PlainBertsekasWithSchedule(
    const std::vector<std::vector<int64_t>>& values, int ell_in,
    const std::vector<int64_t>& eps_scaled, int max_iterations, const BertsekasTuning& tuning) {
  PA_RETURN_IF_ERROR(ValidateAuctionInput(values, ell_in));
  PA_RETURN_IF_ERROR(ValidateBertsekasTuning(tuning));
  PA_RETURN_IF_ERROR(CheckMaxIterations(max_iterations));
  if (eps_scaled.empty()) return Status::InvalidArgument("epsilon schedule is empty");
  for (size_t k = 0; k < eps_scaled.size(); ++k) {
    if (eps_scaled[k] < 1) {
      return Status::InvalidArgument("epsilon " + std::to_string(k) + " of the schedule is " +
                                     std::to_string(eps_scaled[k]) + ", must be at least 1");
    }
  }
  if (eps_scaled.back() != 1) {
    return Status::InvalidArgument("the last epsilon of the schedule must be 1, got " +
                                   std::to_string(eps_scaled.back()));
  }
  return RunBertsekas(values, ell_in, eps_scaled, max_iterations, tuning);
}

int PaperCompareBits(int ell_in, int r_bits, int64_t eps) {
  const int eps_bits = CeilLog2(static_cast<uint64_t>(std::max<int64_t>(eps, 1)));
  return r_bits + std::max(ell_in + 1, eps_bits) + 2;
}

namespace {

// InvalidArgument unless every matrix is M x M with entries in [0, 2^r_bits).
Status CheckPerturbations(const std::vector<Matrix>& perturbations, int M, int r_bits) {
  const int64_t R = int64_t{1} << r_bits;
  for (size_t it = 0; it < perturbations.size(); ++it) {
    const Matrix& rho = perturbations[it];
    const std::string name = "perturbation " + std::to_string(it);
    if (rho.size() != static_cast<size_t>(M)) {
      return Status::InvalidArgument(name + " has " + std::to_string(rho.size()) +
                                     " rows, expected " + std::to_string(M));
    }
    for (size_t i = 0; i < rho.size(); ++i) {
      if (rho[i].size() != static_cast<size_t>(M)) {
        return Status::InvalidArgument(name + " row " + std::to_string(i) + " has " +
                                       std::to_string(rho[i].size()) + " entries, expected " +
                                       std::to_string(M));
      }
      for (size_t j = 0; j < rho[i].size(); ++j) {
        if (rho[i][j] < 0 || rho[i][j] >= R) {
          return Status::InvalidArgument(name + " at row " + std::to_string(i) + ", task " +
                                         std::to_string(j) + " is outside [0, 2^" +
                                         std::to_string(r_bits) + ")");
        }
      }
    }
  }
  return Status::Ok();
}

}  // namespace

// The paper's rule (Protocol 2, lines 5-24), with the tie-breaking noise kept out of the bids:
// u = v - p in original units; robot i picks the first maximum of the key
// K_ij = u_ij * 2^r + rho_ij, so the noise (rho < 2^r) only decides between equal utilities;
// delta_i = u_i(1) - u_i(2), the gap of the true utilities (floor(K / 2^r) recovers u from the
// key); inc = min delta, inc <= 1 -> eps; p_j += inc where C_j > 1.
//
// Why the answer is an exact optimum: at the matching iteration every robot holds a maximum of
// its key, hence of its utility v[i][.] - p (a larger utility means a larger key), at common
// prices: a competitive equilibrium, optimal by LP duality.
//
// Why PaperCompareBits suffices: only differences within a row (keys, and the gaps derived from
// them) and between gaps are compared, so only price differences matter. Let D < 2^ell_in be the
// value spread. Prices start equal; when task j is raised and k is not, a robot i chose j, so
// p_j - p_k <= v_ij - v_ik and delta_i <= u_ij - u_ik: after the raise p_j - p_k <= D if
// inc = min delta, <= D + eps if inc = eps. Hence |p_j - p_k| <= D + eps throughout, utilities
// within a row differ by at most 2D + eps, keys by less than (2D + eps + 1) 2^r
// < 2^(PaperCompareBits - 1), and 0 <= delta <= 2D + eps. The loop checks the key spread.
Result<PlainAuctionResult> PlainPaper(
    const std::vector<std::vector<int64_t>>& values, int ell_in,
    const std::vector<std::vector<std::vector<int64_t>>>& perturbations, int r_bits, int64_t eps,
    int max_iterations) {
  PA_RETURN_IF_ERROR(ValidateAuctionInput(values, ell_in));
  PA_RETURN_IF_ERROR(CheckMaxIterations(max_iterations));
  if (r_bits < 0 || r_bits > 32) {
    return Status::InvalidArgument("r_bits must be in [0, 32], got " + std::to_string(r_bits));
  }
  if (eps < 1) {
    return Status::InvalidArgument("eps must be at least 1, got " + std::to_string(eps));
  }
  const int n = static_cast<int>(values.size());
  const int m = static_cast<int>(values[0].size());
  int M = 0;
  const Matrix padded = PadToSquare(values, &M);
  PA_RETURN_IF_ERROR(CheckPerturbations(perturbations, M, r_bits));
  const i128 R = static_cast<i128>(1) << r_bits;
  const I128Matrix VR = Scale(padded, R);  // v * 2^r; iteration it adds its noise
  const i128 limit = static_cast<i128>(1) << (PaperCompareBits(ell_in, r_bits, eps) - 1);

  std::vector<i128> price(static_cast<size_t>(M), 0);    // original units
  std::vector<i128> price_r(static_cast<size_t>(M), 0);  // price * 2^r
  std::vector<int> choice(static_cast<size_t>(M));
  std::vector<int> count(static_cast<size_t>(M));
  std::vector<i128> row(static_cast<size_t>(M));
  PlainAuctionResult result;
  while (true) {
    if (result.iterations >= max_iterations) return CapReached(max_iterations);
    if (static_cast<size_t>(result.iterations) >= perturbations.size()) {
      return Status::InvalidArgument("not enough perturbations");
    }
    const Matrix& rho = perturbations[static_cast<size_t>(result.iterations)];
    ++result.iterations;
    // 1: one-hot of the first maximum of the keys per row, gap of the true utilities.
    std::fill(count.begin(), count.end(), 0);
    i128 inc = 0;
    for (int i = 0; i < M; ++i) {
      const size_t si = static_cast<size_t>(i);
      i128 lowest = 0;
      for (size_t j = 0; j < static_cast<size_t>(M); ++j) {
        row[j] = VR[si][j] + rho[si][j];
        lowest = j == 0 ? row[j] - price_r[j] : std::min(lowest, row[j] - price_r[j]);
      }
      const Top2 t = TopTwo(row, price_r);  // keys K = u * 2^r + rho
      if (t.w1 - lowest >= limit) return Status::Internal("a paper key left the comparison range");
      choice[si] = t.j;
      ++count[static_cast<size_t>(t.j)];
      const i128 delta = (t.w1 >> r_bits) - (t.w2 >> r_bits);  // floor: u = floor(K / 2^r)
      if (i == 0 || delta < inc) inc = delta;
    }
    // 2: match iff every task is chosen exactly once.
    bool match = true;
    for (int j = 0; j < M; ++j) match = match && count[static_cast<size_t>(j)] == 1;
    if (match) break;
    // 3-4: raise the price of every over-demanded task.
    if (inc <= 1) inc = eps;
    for (size_t j = 0; j < static_cast<size_t>(M); ++j) {
      if (count[j] <= 1) continue;
      i128 sum = 0;
      if (AddOverflow(price[j], inc, &sum) || sum > (static_cast<i128>(1) << 90)) {
        return Status::OutOfRange("paper auction prices exceed 90 bits");
      }
      price[j] = sum;
      price_r[j] = sum * R;
    }
  }
  result.assignment = RealAssignment(choice, n, m);
  return result;
}

std::vector<std::vector<std::vector<int64_t>>> PerturbationsFromSeed(int M, int r, int count,
                                                                     uint64_t seed) {
  std::vector<std::vector<std::vector<int64_t>>> out;
  if (M < 1 || count < 1) return out;
  r = std::clamp(r, 0, 32);
  std::mt19937_64 gen(seed);
  out.reserve(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    Matrix rho(static_cast<size_t>(M), std::vector<int64_t>(static_cast<size_t>(M), 0));
    for (auto& row : rho) {
      for (auto& x : row) {
        const uint64_t word = gen();
        x = r == 0 ? 0 : static_cast<int64_t>(word >> (64 - r));
      }
    }
    out.push_back(std::move(rho));
  }
  return out;
}

}  // namespace privauction
