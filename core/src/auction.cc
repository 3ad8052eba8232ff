#include "privauction/auction.h"

#include <algorithm>
#include <string>

#include "auction_internal.h"
#include "privauction/committee.h"
#include "privauction/comparison.h"
#include "privauction/preprocessing.h"
#include "privauction/value_bits.h"

namespace privauction::internal {

// ---- shared by both algorithms (auction_internal.h) -----------------------------------------

Status PrepSupply::Ensure(int iterations_left) {
  if (ltz_.remaining() >= ltz_per_iter_ && powers_.remaining() >= powers_per_iter_ &&
      noise_.remaining() >= noise_per_iter_) {
    return Status::Ok();
  }
  // About 16 bytes per element, and every element goes to every peer: keep one refill under
  // ~1 M elements, 16 MB per peer (a 15-party 15 x 15 run in one process reached 24 GB with
  // 4 M and was killed; with 1 M it peaked at 7.5 GB).
  const size_t per_iter_elems =
      ltz_per_iter_ * static_cast<size_t>(diff_bits_) + powers_per_iter_ * degree_ +
      noise_per_iter_ * noise_bits_ + 1;
  const size_t cap = std::max<size_t>(1, (size_t{1} << 20) / per_iter_elems);
  size_t batch = std::min<size_t>({next_batch_, cap, static_cast<size_t>(std::max(1, iterations_left))});
  next_batch_ = std::min<size_t>(next_batch_ * 2, 64);
  std::vector<MaskShape> shapes = {MaskShape{ltz_per_iter_ * batch, diff_bits_ - 1, kappa_ + 1}};
  if (noise_per_iter_ > 0) shapes.push_back(MaskShape{noise_per_iter_ * batch, noise_bits_, kappa_ + 1});
  PA_ASSIGN_OR_RETURN(Preprocessed pre,
                      Preprocess(e_, shapes, {PowerShape{powers_per_iter_ * batch, degree_}},
                                 squares_));
  ltz_ = MaskPool(std::move(pre.masks[0]));
  if (noise_per_iter_ > 0) noise_ = MaskPool(std::move(pre.masks[1]));
  powers_ = PowerPool(std::move(pre.powers[0]));
  return Status::Ok();
}

Result<Shares> PrepSupply::Noise(size_t count) {
  size_t first = 0;
  if (!noise_.Take(count, &first)) return Status::Internal("noise pool exhausted");
  return Shares(noise_.batch().low.begin() + first, noise_.batch().low.begin() + first + count);
}

Shares Flatten(const Matrix& m) {
  Shares out;
  for (const Shares& r : m) out.insert(out.end(), r.begin(), r.end());
  return out;
}

}  // namespace privauction::internal

namespace privauction {

std::vector<int64_t> BertsekasEpsilons(const AuctionParams& p, int n, int m) {
  if (!p.epsilon_scaled.empty()) return p.epsilon_scaled;
  const bool forward_only = ResolveTuning(p.bertsekas, n, m).reverse_after == 0;
  return EpsilonSchedule(std::max(n, m), p.ell, p.schedule, forward_only);
}

int AuctionDiffBits(const AuctionParams& p, int n, int m) {
  const int M = std::max(n, m);
  if (p.algorithm == AuctionAlgorithm::kBertsekas) {
    if (ResolveTuning(p.bertsekas, n, m).rectangular == 1) {
      return RectangularCompareBits(p.ell, std::min(n, m));
    }
    const std::vector<int64_t> schedule = BertsekasEpsilons(p, n, m);
    const int64_t eps_max =
        schedule.empty() ? 1 : *std::max_element(schedule.begin(), schedule.end());
    const bool forward_only = ResolveTuning(p.bertsekas, n, m).reverse_after == 0;
    return BertsekasCompareBits(p.ell, M, eps_max, forward_only);
  }
  return PaperCompareBits(p.ell, p.perturbation_bits, p.epsilon);
}

bool HasTestHooks(const AuctionParams& p) {
  return p.test_hooks.reveal_perturbation || p.test_hooks.noise_sink != nullptr ||
         p.test_hooks.allow_small_kappa;
}

Status CheckAuctionSetup(const Engine& e, const AuctionShape& shape, const AuctionParams& p) {
  if (e.threshold() < 1) {
    return Status::InvalidArgument(
        "t = 0: with " + std::to_string(e.parties()) +
        " parties no coalition bound holds and every party would see every valuation; add a "
        "helper peer (N >= 3 gives t >= 1)");
  }
  if (shape.robots < 1) return Status::InvalidArgument("an auction needs at least one robot");
  if (shape.robots > e.endpoint_count()) {
    return Status::InvalidArgument("more robots than parties");
  }
  if (shape.tasks < 1) return Status::InvalidArgument("the task list is empty");
  if (shape.tasks > 256 || shape.robots > 256) {
    return Status::InvalidArgument("at most 256 robots and 256 tasks");
  }
  if (p.ell < 2 || p.ell > 62) return Status::InvalidArgument("ell must be in [2, 62]");
  if (p.derive_ell && !p.epsilon_scaled.empty()) {
    return Status::InvalidArgument("a derived value range needs the default epsilon schedule");
  }
  if (p.kappa < kMinKappa && !p.test_hooks.allow_small_kappa) {
    return Status::InvalidArgument("kappa must be at least " + std::to_string(kMinKappa) +
                                   " (statistical security of every masked opening), got " +
                                   std::to_string(p.kappa));
  }
  if (p.max_iterations < 1) return Status::InvalidArgument("max_iterations must be >= 1");
  if (p.fixed_iterations < 0) return Status::InvalidArgument("fixed_iterations must be >= 0");
  if (p.epsilon < 1 || p.epsilon > (int64_t{1} << 20)) {
    return Status::InvalidArgument("epsilon must be in [1, 2^20]");
  }
  if (p.perturbation_bits < 0 || p.perturbation_bits > 32) {
    return Status::InvalidArgument("perturbation bits must be in [0, 32]");
  }
  if (p.sz_trials < 1 || p.sz_trials > 64) return Status::InvalidArgument("k must be in [1, 64]");
  if (p.algorithm == AuctionAlgorithm::kBertsekas) {
    PA_RETURN_IF_ERROR(ValidateBertsekasTuning(p.bertsekas));
    if (p.epsilon_scaled.empty()) {
      PA_RETURN_IF_ERROR(ValidateScheduleParams(p.schedule));
    } else {
      for (int64_t x : p.epsilon_scaled) {
        if (x < 1) return Status::InvalidArgument("epsilon schedule entries must be >= 1");
      }
      if (p.epsilon_scaled.back() != 1) {
        return Status::InvalidArgument("the epsilon schedule must end with 1 (exact optimum)");
      }
    }
  }
  const int bits = AuctionDiffBits(p, shape.robots, shape.tasks);
  PA_RETURN_IF_ERROR(CheckComparisonParams(e.field(), ComparisonParams{bits, p.kappa}));
  return CheckMaskBound(e, bits, p.kappa + 1);
}

namespace {

// This party's own row, checked: a robot's invalid row aborts the session (peers stop waiting);
// a party that is not a robot has none.
Status CheckOwnRow(const std::vector<int64_t>& row, bool robot, int m, int ell) {
  if (!robot) {
    return row.empty() ? Status::Ok() : Status::InvalidArgument("helpers have no valuations");
  }
  PA_RETURN_IF_ERROR(ValidateAuctionInput({row}, ell));
  if (static_cast<int>(row.size()) != m) {
    return Status::InvalidArgument("the valuation row has " + std::to_string(row.size()) +
                                   " values, expected " + std::to_string(m));
  }
  return Status::Ok();
}

// Input: every robot that is a party shares its row among the parties (one round); in
// committee mode the other robots' rows come from them as clients (no round). `per_robot` is
// m, or m + 1 when each row ends with its extent (a derived range).
Result<std::vector<Shares>> InputRows(Engine& e, int n, size_t per_robot,
                                      const std::vector<Fp>& mine) {
  std::vector<size_t> counts(e.parties(), 0);
  std::vector<int> clients;
  for (int k = 0; k < e.parties(); ++k) {
    if (e.endpoint(k) < n) counts[k] = per_robot;
  }
  for (int r = 0; r < n; ++r) {
    if (std::find(e.endpoints().begin(), e.endpoints().end(), r) == e.endpoints().end()) {
      clients.push_back(r);
    }
  }
  e.SetPhase("input dealing");  // names an integrity failure, on every party
  e.SetCostPhase("input");
  PA_ASSIGN_OR_RETURN(std::vector<Shares> member_rows, e.Input(counts, mine));
  std::vector<Shares> client_rows;
  if (!clients.empty()) {
    PA_ASSIGN_OR_RETURN(client_rows, e.ReceiveClientInputs(clients, per_robot));
  }
  // Malicious security: every dealt row is checked to lie on degree-t polynomials before the
  // auction computes on it (no rounds in semi-honest mode).
  PA_RETURN_IF_ERROR(e.Verify("the check of the rows"));
  std::vector<Shares> rows(n);
  for (int k = 0; k < e.parties(); ++k) {
    if (e.endpoint(k) < n) rows[e.endpoint(k)] = std::move(member_rows[k]);
  }
  for (size_t c = 0; c < clients.size(); ++c) rows[clients[c]] = std::move(client_rows[c]);
  return rows;
}

// Private outputs: robot i learns sum_{j<m} j * A[i][j] + m * sum_{j>=m} A[i][j], nobody else
// does. Every padding column maps to the one public value m ("no task"): which padding column a
// robot got depends on the other robots' rows and must not reach it. Without padding columns
// (the rectangular auction with more robots than tasks) a robot's row may be empty, and
// "no task" is m (1 - sum_{j<m} A[i][j]) (`rows_may_be_empty`). Robots that are parties get
// theirs in one round; clients get their shares and the public iteration count.
Result<std::optional<int>> OutputTasks(Engine& e, int n, int m, const internal::Matrix& A,
                                       bool rows_may_be_empty, int iterations) {
  const Field& f = e.field();
  const int M = static_cast<int>(A[0].size());
  const Fp no_task = f.FromInt(m);
  std::vector<Shares> task(n), per(e.parties()), per_client;
  std::vector<Fp> mine;
  WipeOnExit wipe(task, per, per_client, mine);
  for (int i = 0; i < n; ++i) {
    Fp x = f.Zero();
    for (int j = 1; j < m; ++j) x = f.Add(x, f.Mul(f.FromInt(j), A[i][j]));
    for (int j = m; j < M; ++j) x = f.Add(x, f.Mul(no_task, A[i][j]));
    if (rows_may_be_empty) {
      Fp none = f.One();
      for (int j = 0; j < m; ++j) none = f.Sub(none, A[i][j]);
      x = f.Add(x, f.Mul(no_task, none));
    }
    task[i] = {x};
  }
  bool any_member_robot = false;
  for (int k = 0; k < e.parties(); ++k) {
    if (e.endpoint(k) < n) {
      per[k] = task[e.endpoint(k)];
      any_member_robot = true;
    }
  }
  std::vector<int> clients;
  for (int r = 0; r < n; ++r) {
    if (std::find(e.endpoints().begin(), e.endpoints().end(), r) == e.endpoints().end()) {
      clients.push_back(r);
      per_client.push_back(task[r]);
    }
  }
  e.SetPhase("outputs");
  e.SetCostPhase("outputs");
  e.BeginOutputs();  // from here on a failure is final (Engine::outputs_begun)
  if (!clients.empty()) {
    PA_RETURN_IF_ERROR(
        e.SendClientOutputs(clients, per_client, {f.FromInt(iterations)}, "assignment"));
  }
  if (any_member_robot) {
    PA_ASSIGN_OR_RETURN(mine, e.OpenToEach(per, "assignment"));
  }
  if (mine.empty()) return std::optional<int>();
  const i128 j = f.ToSigned(mine[0]);
  // Only a deviating party can cause this (in malicious mode Verify has caught it before):
  // end the session so that the others do not wait for this party's confirmation.
  if (j < 0 || j > m) return e.Abort(Status::Internal("assignment out of range"));
  return j < m ? std::optional<int>(static_cast<int>(j)) : std::nullopt;
}

}  // namespace

// The rectangular auction: the smaller side bids (robots for tasks when n < m, tasks for robots
// when n > m) on V = v (R + 1), R = min(n, m); returns A with robots as rows, n x m.
Result<internal::Matrix> RectangularAssignment(Engine& e, int n, int m, const AuctionParams& p,
                                               const BertsekasTuning& tuning,
                                               const std::vector<Shares>& rows, int* iterations) {
  const Field& f = e.field();
  const int R = std::min(n, m), C = std::max(n, m);
  const bool transposed = n > m;
  internal::Ctx c{e, f, p, C, AuctionDiffBits(p, n, m), internal::Matrix(R, Shares(C)), tuning};
  WipeOnExit wipe_values(c.V);
  const Fp scale = f.FromInt(R + 1);
  for (int r = 0; r < R; ++r) {
    for (int k = 0; k < C; ++k) c.V[r][k] = f.Mul(transposed ? rows[k][r] : rows[r][k], scale);
  }
  PA_ASSIGN_OR_RETURN(internal::Matrix owner, internal::RunRectangular(c, R, C, iterations));
  if (!transposed) return owner;
  WipeOnExit wipe_owner(owner);
  internal::Matrix A(n, Shares(m));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) A[i][j] = owner[j][i];
  }
  return A;
}

namespace {

// The auction on the shared rows, at p.ell (derived or not); A holds the assignment's shares.
Result<AuctionOutcome> RunOnRows(Engine& e, int n, int m, const AuctionParams& p,
                                 const std::vector<Shares>& rows, internal::Matrix& A,
                                 AuctionOutcome out) {
  const Field& f = e.field();
  const int M = std::max(n, m);
  const BertsekasTuning tuning = ResolveTuning(p.bertsekas, n, m);
  if (p.algorithm == AuctionAlgorithm::kBertsekas && tuning.rectangular == 1) {
    PA_ASSIGN_OR_RETURN(A, RectangularAssignment(e, n, m, p, tuning, rows, &out.iterations));
    PA_ASSIGN_OR_RETURN(out.task, OutputTasks(e, n, m, A, n > m, out.iterations));
    return out;
  }
  internal::Ctx c{e, f, p, M, AuctionDiffBits(p, n, m), internal::Matrix(M, Shares(M, f.Zero())),
                  tuning};
  WipeOnExit wipe_values(c.V);
  if (p.algorithm == AuctionAlgorithm::kBertsekas) {
    const Fp scale = f.FromInt(static_cast<int64_t>(M) * (M + 1));
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) c.V[i][j] = f.Mul(rows[i][j], scale);
    }
    PA_ASSIGN_OR_RETURN(A, internal::RunBertsekas(c, &out.iterations));
  } else {
    // V = v in original units; the keys and the fresh noise are formed inside the iteration.
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) c.V[i][j] = rows[i][j];
    }
    PA_ASSIGN_OR_RETURN(A, internal::RunPaper(c, &out.iterations,
                                              p.test_hooks.reveal_perturbation ? &out.perturbations
                                                                               : nullptr));
  }
  PA_ASSIGN_OR_RETURN(out.task, OutputTasks(e, n, m, A, false, out.iterations));
  return out;
}

// A member's auction on its checked row: deal, derive the range if asked, run, output.
Result<AuctionOutcome> RunMember(Engine& e, int n, int m, bool robot, const AuctionParams& p,
                                 const std::vector<int64_t>& my_row) {
  const Field& f = e.field();
  // The row, every row's shares, the valuation matrix and the assignment's shares are wiped
  // on every way out (issue 23: a core dump after an auction held two of three row values).
  std::vector<Fp> mine;
  std::vector<Shares> rows;
  Shares extents;  // a derived range: each robot's RowExtent, dealt after its row
  internal::Matrix A;
  WipeOnExit wipe(mine, rows, extents, A);
  mine.reserve(my_row.size() + 1);  // a reallocation would free an unwiped copy
  for (int64_t v : my_row) mine.push_back(f.FromInt(v));
  if (p.derive_ell && robot) mine.push_back(f.FromInt(RowExtent(my_row)));
  PA_ASSIGN_OR_RETURN(rows, InputRows(e, n, static_cast<size_t>(m) + (p.derive_ell ? 1 : 0), mine));
  SecureWipe(mine);
  AuctionOutcome out;
  AuctionParams derived = p;
  if (p.derive_ell) {
    extents.reserve(rows.size());
    for (Shares& r : rows) {
      extents.push_back(r.back());
      SecureWipe(&r.back(), sizeof(Fp));  // beyond the row's size once popped
      r.pop_back();
    }
    e.SetPhase("the value range");
    PA_ASSIGN_OR_RETURN(derived.ell, DeriveValueBits(e, extents, p.ell, p.kappa));
    derived.derive_ell = false;
  }
  out.value_bits = derived.ell;
  return RunOnRows(e, n, m, derived, rows, A, std::move(out));
}

}  // namespace

Result<AuctionOutcome> RunAuction(Engine& e, const AuctionShape& shape, const AuctionParams& p,
                                  const std::vector<int64_t>& my_row) {
  Status setup = CheckAuctionSetup(e, shape, p);
  if (!setup.ok()) {
    // Clients cannot check the engine's parameters; in committee mode they must hear of it.
    if (e.committee_mode()) (void)e.Abort(setup);
    return setup;
  }
  const int n = shape.robots, m = shape.tasks;
  const bool robot = e.endpoint(e.self()) < n;
  Status own = CheckOwnRow(my_row, robot, m, p.ell);
  if (!own.ok()) {
    if (robot) (void)e.Abort(own);  // peers stop waiting for this robot's input
    return own;
  }
  Result<AuctionOutcome> r = RunMember(e, n, m, robot, p, my_row);
  // A failure every member reaches at the same point and that is not an engine abort (the
  // iteration cap, an unfinished fixed-iteration run, a rare random event of the determinant):
  // in committee mode the clients must hear of it, or they would wait out their output timeout.
  if (!r.ok() && !r.status().abort_info() && e.committee_mode()) (void)e.Abort(r.status());
  return r;
}

Result<AuctionOutcome> RunAuctionClient(CommitteeClient& client, const AuctionShape& shape,
                                        const AuctionParams& p, const std::vector<int64_t>& my_row) {
  const Field& f = client.field();
  const int m = shape.tasks;
  if (client.self() >= shape.robots) {
    return Status::InvalidArgument("a committee client is a robot; helpers compute or stay out");
  }
  Status own = CheckOwnRow(my_row, true, m, p.ell);
  if (!own.ok()) {
    (void)client.Abort(own);
    return own;
  }
  std::vector<Fp> mine;
  mine.reserve(my_row.size() + 1);  // a reallocation would free an unwiped copy
  for (int64_t v : my_row) mine.push_back(f.FromInt(v));
  if (p.derive_ell) mine.push_back(f.FromInt(RowExtent(my_row)));  // the members derive ell
  Status sent = client.SendInputs(mine);
  SecureWipe(mine.data(), mine.size() * sizeof(Fp));
  PA_RETURN_IF_ERROR(sent);
  PA_ASSIGN_OR_RETURN(std::vector<Fp> got, client.ReceiveOutputs(1, 1));
  AuctionOutcome out;
  const i128 j = f.ToSigned(got[0]);
  const i128 iterations = f.ToSigned(got[1]);
  SecureWipe(got.data(), got.size() * sizeof(Fp));
  if (j < 0 || j > m || iterations < 0 || iterations > p.max_iterations + p.fixed_iterations) {
    return Status::DataLoss("the committee's output is out of range");
  }
  if (j < m) out.task = static_cast<int>(j);
  out.iterations = static_cast<int>(iterations);
  return out;
}

}  // namespace privauction
