#include "privauction/auction_plain.h"

#include <algorithm>
#include <cstddef>
#include <random>
#include <string>
#include <utility>

#include "privauction/field.h"

// Choice of the default EpsilonScheduleParams (start_divisor = 128, theta = 10,
// keep_cs_assignments = false): measured with tools/schedule_study.cc on ride-share (tight
// ell_in = 9) and uniform [0, 1e5] (tight ell_in = 18) instances, 30 per size m = n = 3, 5, 7,
// 10, 15, 20, over start_divisor in {1, 2, 4, ..., 512}, theta in {2, 3, 4, 6, 8, 10, 16, 32},
// both phase-start variants, and alternative public starts ceil(2^ell_in (M+1) / (d M)) and
// ceil(2^ell_in (M+1) / (d M^2)). No candidate meets the target (median <= 4m and max <= 12m in
// every cell), neither at the tight ell_in (least violation: d = 64, theta = 6, 1.17x: uniform
// m = 3 median 14 > 12, ride-share m = 20 median 93 > 80) nor at ell_in = 32 (least violation
// 3.8x, with the start / M^2; 3.8-4.5x for all of the 8 best). Keeping the eps-CS
// assignments costs 9-11% more iterations at the tight ell_in for the good (d, theta) (best:
// score 45.65 vs 41.61, score = sum over the 12 cells of mean/m), and saves 4-8% at ell_in = 32.
// The best score is d = 128, theta = 16 (41.61, 13982 iterations in total); d = 128, theta = 10
// is within 1% (42.02) with the lowest total (13974; hold-out of 100 per cell: 14128 vs 14107)
// and needs 19% fewer iterations at ell_in = 32 (score 250 vs 308), hence the default. Median /
// max iterations with it:
//   ride-share m = 3..20:  4/13 15/36 25/83 41/87 74/170 107/268
//   uniform    m = 3..20: 10/16 13/32 19/41 36/65 38/74  57/103
// (plain eps = 1: ride-share 2/18 ... 1128/2934, uniform 2/9 ... 42/226; the same defaults with
// keep_cs_assignments: ride-share 5/12 17/37 26/84 39/88 79/156 107/258, uniform 14/19 19/35
// 25/45 38/69 47/94 61/112).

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

std::vector<int> RealAssignment(const std::vector<int>& task_of, int n, int m) {
  std::vector<int> out(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const int j = task_of[static_cast<size_t>(i)];
    out[static_cast<size_t>(i)] = (j >= 0 && j < m) ? j : -1;
  }
  return out;
}

// Why keep_cs_assignments still gives an exact optimum. Invariant: every assigned robot i with
// task j satisfies eps-CS for the current phase's eps: u[i][j] >= max_l u[i][l] - eps, u = V - p.
// - A robot that wins j pays its bid p[j] = V[i][j] - w2 + eps, so u[i][j] = w2 - eps, with w2
//   the best utility over the other tasks at the prices of that iteration.
// - Prices only rise: a price changes only for a task that received bids, to a bid, and every
//   bid exceeds the current price (bid = p[j*] + (w1 - w2) + eps). So max_{l != j} u[i][l]
//   never rises, and p[j] does not change while i owns j (a new price for j means a new owner).
//   Hence eps-CS is preserved as long as i owns j.
// - Phase k >= 2 has eps_k <= eps_{k-1}: keeping exactly the robots that pass the eps_k check
//   (the others become unassigned, their tasks unowned) re-establishes the invariant for eps_k;
//   clearing everyone (the other variant) trivially does too.
// - The final phase ends with everyone assigned and eps = 1 scaled = 1/(M+1) original units: a
//   perfect matching satisfying 1-CS is within M * 1/(M+1) < 1 of the optimum in original units,
//   and the values are integers, so it is an exact optimum.
// Termination within a phase is the usual auction argument: every winning bid raises a price by
// more than eps, an owned task stays owned, and a task that is unowned keeps its price, so the
// prices of the owned tasks cannot rise without bound while some task is unowned.
Result<PlainAuctionResult> RunBertsekas(const Matrix& values, const std::vector<int64_t>& eps_list,
                                        int max_iterations, bool keep_cs_assignments) {
  const int n = static_cast<int>(values.size());
  const int m = static_cast<int>(values[0].size());
  int M = 0;
  const Matrix padded = PadToSquare(values, &M);
  const I128Matrix V = Scale(padded, static_cast<i128>(M) + 1);

  std::vector<i128> price(static_cast<size_t>(M), 0);
  std::vector<int> owner(static_cast<size_t>(M), -1);    // task -> robot, -1: none
  std::vector<int> task_of(static_cast<size_t>(M), -1);  // robot -> task, -1: unassigned
  std::vector<i128> best_bid(static_cast<size_t>(M));
  std::vector<int> best_bidder(static_cast<size_t>(M));
  std::vector<int> bid_task(static_cast<size_t>(M));
  std::vector<i128> bid_value(static_cast<size_t>(M));

  PlainAuctionResult result;
  int unassigned = M;
  for (size_t phase = 0; phase < eps_list.size(); ++phase) {
    const i128 eps = eps_list[phase];
    if (keep_cs_assignments && phase > 0) {
      // Keep i's task j iff u[i][j] >= max_l u[i][l] - eps (all at the current prices).
      for (int i = 0; i < M; ++i) {
        const int j = task_of[static_cast<size_t>(i)];
        if (j < 0) continue;
        const std::vector<i128>& row = V[static_cast<size_t>(i)];
        i128 best = row[0] - price[0];
        for (int l = 1; l < M; ++l) {
          best = std::max(best, row[static_cast<size_t>(l)] - price[static_cast<size_t>(l)]);
        }
        if (row[static_cast<size_t>(j)] - price[static_cast<size_t>(j)] < best - eps) {
          task_of[static_cast<size_t>(i)] = -1;
          owner[static_cast<size_t>(j)] = -1;
          ++unassigned;
        }
      }
    } else {
      // New phase: everyone unassigned, prices kept.
      std::fill(owner.begin(), owner.end(), -1);
      std::fill(task_of.begin(), task_of.end(), -1);
      unassigned = M;
    }
    int phase_iters = 0;
    while (unassigned > 0) {
      if (result.iterations >= max_iterations) return CapReached(max_iterations);
      ++result.iterations;
      ++phase_iters;
      // 1-2: every unassigned robot computes its bid against the prices of this iteration.
      for (int i = 0; i < M; ++i) {
        if (task_of[static_cast<size_t>(i)] >= 0) continue;
        const Top2 t = TopTwo(V[static_cast<size_t>(i)], price);
        bid_task[static_cast<size_t>(i)] = t.j;
        bid_value[static_cast<size_t>(i)] = V[static_cast<size_t>(i)][static_cast<size_t>(t.j)] -
                                            t.w2 + eps;
      }
      // 3: per task, the highest bid wins, ties to the lowest robot index.
      std::fill(best_bidder.begin(), best_bidder.end(), -1);
      for (int i = 0; i < M; ++i) {
        if (task_of[static_cast<size_t>(i)] >= 0) continue;
        const size_t j = static_cast<size_t>(bid_task[static_cast<size_t>(i)]);
        if (best_bidder[j] < 0 || bid_value[static_cast<size_t>(i)] > best_bid[j]) {
          best_bidder[j] = i;
          best_bid[j] = bid_value[static_cast<size_t>(i)];
        }
      }
      for (int j = 0; j < M; ++j) {
        const int w = best_bidder[static_cast<size_t>(j)];
        if (w < 0) continue;
        price[static_cast<size_t>(j)] = best_bid[static_cast<size_t>(j)];
        const int prev = owner[static_cast<size_t>(j)];
        if (prev >= 0) {
          task_of[static_cast<size_t>(prev)] = -1;
          ++unassigned;
        }
        owner[static_cast<size_t>(j)] = w;
        task_of[static_cast<size_t>(w)] = j;
        --unassigned;
      }
    }
    result.phase_iterations.push_back(phase_iters);
  }
  result.assignment = RealAssignment(task_of, n, m);
  return result;
}

}  // namespace

Status ValidateScheduleParams(const EpsilonScheduleParams& p) {
  if (p.start_divisor < 1) {
    return Status::InvalidArgument("epsilon schedule start_divisor must be at least 1, got " +
                                   std::to_string(p.start_divisor));
  }
  if (p.theta < 2) {
    return Status::InvalidArgument("epsilon schedule theta must be at least 2, got " +
                                   std::to_string(p.theta));
  }
  return Status::Ok();
}

std::vector<int64_t> EpsilonSchedule(int M, int ell_in, const EpsilonScheduleParams& p) {
  M = std::max(M, 1);
  ell_in = std::clamp(ell_in, 2, 62);
  const i128 divisor = std::max<int64_t>(p.start_divisor, 1);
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

Result<PlainAuctionResult> PlainBertsekas(const std::vector<std::vector<int64_t>>& values,
                                          int ell_in, const EpsilonScheduleParams& schedule,
                                          int max_iterations) {
  PA_RETURN_IF_ERROR(ValidateAuctionInput(values, ell_in));
  PA_RETURN_IF_ERROR(ValidateScheduleParams(schedule));
  PA_RETURN_IF_ERROR(CheckMaxIterations(max_iterations));
  const int M = static_cast<int>(std::max(values.size(), values[0].size()));
  return RunBertsekas(values, EpsilonSchedule(M, ell_in, schedule), max_iterations,
                      schedule.keep_cs_assignments);
}

Result<PlainAuctionResult> PlainBertsekasWithSchedule(
    const std::vector<std::vector<int64_t>>& values, int ell_in,
    const std::vector<int64_t>& eps_scaled, int max_iterations, bool keep_cs_assignments) {
  PA_RETURN_IF_ERROR(ValidateAuctionInput(values, ell_in));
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
  return RunBertsekas(values, eps_scaled, max_iterations, keep_cs_assignments);
}

// Why the answer is an exact optimum for v. Let A be the permutation of the matching iteration
// it, V = V_it = v * S + perturbations[it], p the prices then. Every robot chose an argmax of
// V[i][.] - p, so for any permutation s: sum_i V[i][A(i)] - sum_j p[j] >=
// sum_i V[i][s(i)] - sum_j p[j], i.e. A maximises sum_i V[i][s(i)]. That sum is
// S * v(s) + rho(s) with 0 <= rho(s) <= M (R - 1) < S, so v(s) > v(A) (a gap of >= 1) would give
// V(s) - V(A) >= S - rho(A) > 0: impossible. The prices persist across iterations (in the same
// scaled units); only the noise is fresh.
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
  // |v| < 2^61, S <= 2^32 * 2^31: |v * S| < 2^124, no overflow here.
  const i128 S = static_cast<i128>(R) * M;
  const I128Matrix VS = Scale(padded, S);  // v * S; iteration it adds its noise
  const i128 eps_inc = static_cast<i128>(eps) * S;  // < 2^63 * 2^63

  std::vector<i128> price(static_cast<size_t>(M), 0);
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
    // 1: one-hot of the first argmax per row of V_it - p, top-two gap.
    std::fill(count.begin(), count.end(), 0);
    i128 inc = 0;
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < M; ++j) {
        row[static_cast<size_t>(j)] = VS[static_cast<size_t>(i)][static_cast<size_t>(j)] +
                                      rho[static_cast<size_t>(i)][static_cast<size_t>(j)];
      }
      const Top2 t = TopTwo(row, price);
      choice[static_cast<size_t>(i)] = t.j;
      ++count[static_cast<size_t>(t.j)];
      const i128 delta = t.w1 - t.w2;
      if (i == 0 || delta < inc) inc = delta;
    }
    // 2: match iff every task is chosen exactly once.
    bool match = true;
    for (int j = 0; j < M; ++j) match = match && count[static_cast<size_t>(j)] == 1;
    if (match) break;
    // 3-4: raise the price of every over-demanded task.
    if (inc <= S) inc = eps_inc;
    for (int j = 0; j < M; ++j) {
      if (count[static_cast<size_t>(j)] <= 1) continue;
      i128 sum = 0;
      if (__builtin_add_overflow(price[static_cast<size_t>(j)], inc, &sum) ||
          sum > (static_cast<i128>(1) << 125)) {
        return Status::OutOfRange("paper auction prices exceed 125 bits");
      }
      price[static_cast<size_t>(j)] = sum;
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
