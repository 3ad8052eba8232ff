// The paper's Protocol 2 on shares (doc/auction.md, "`paper`"), with fresh secret tie-breaking
// noise per iteration and the exact or the Schwartz-Zippel match test.

#include "auction_internal.h"

#include <string>

#include "privauction/argmax.h"
#include "privauction/determinant.h"
#include "privauction/small_range.h"

namespace privauction::internal {

namespace {

size_t PaperLtzPerIter(int M) {
  return PairwiseComparisons(std::vector<size_t>(M, M)) +
         PairwiseComparisons({static_cast<size_t>(M)}) + 2 * M;
}
size_t PaperPowersPerIter(int M) { return static_cast<size_t>(M) * M + 2 * M + 2; }

struct PaperStep {
  Shares a;         // one-hot assignment, row-major
  Fp match;         // [A is a permutation] (exact test)
  Shares new_prices;
};

// What the bids of one iteration leave for the match test and the price update.
struct PaperBids {
  Shares a;      // one-hot choice per robot (the first maximum of its keys), row-major
  Shares count;  // C_j = sum_i a_ij
  Shares empty;  // [C_j == 0]
  Shares delta;  // u_i(1) - u_i(2): the gap of the true utilities
};

// Fresh secret tie-breaking noise rho in [0, 2^r), M x M row-major; opened only in tests.
Result<Shares> PaperNoise(Ctx& c, PrepSupply& prep,
                          std::vector<std::vector<std::vector<int64_t>>>* revealed_noise) {
  const Field& f = c.f;
  const int M = c.M;
  Shares rho(static_cast<size_t>(M) * M, f.Zero());
  if (c.p.perturbation_bits > 0) {
    PA_ASSIGN_OR_RETURN(rho, prep.Noise(rho.size()));
  }
  if (revealed_noise != nullptr) {
    PA_ASSIGN_OR_RETURN(std::vector<Fp> opened, c.e.Open(rho, "perturbation (test only)"));
    std::vector<std::vector<int64_t>> m(M, std::vector<int64_t>(M));
    for (int k = 0; k < M * M; ++k) m[k / M][k % M] = static_cast<int64_t>(f.ToSigned(opened[k]));
    if (c.p.test_hooks.noise_sink) c.p.test_hooks.noise_sink(m);
    revealed_noise->push_back(std::move(m));
  }
  return rho;
}

// Lines 5-8 of Protocol 2: u = v - p (original units), argmax by the key u * 2^r + rho (the
// noise only orders equal utilities), delta from the utilities of the top two keys.
Result<PaperBids> PaperBid(Ctx& c, PrepSupply& prep, const Shares& prices, const Shares& rho) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int M = c.M;
  const Fp R = f.FromInt(int64_t{1} << c.p.perturbation_bits);
  Matrix u(M, Shares(M)), key(M, Shares(M));
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) {
      u[i][j] = f.Sub(c.V[i][j], prices[j]);
      key[i][j] = f.Add(f.Mul(u[i][j], R), rho[i * M + j]);
    }
  }
  PA_ASSIGN_OR_RETURN(Matrix ranks, PairwiseRanks(e, key, Extremum::kMax, c.diff_bits, prep.ltz()));
  std::vector<std::vector<Fp>> tables = {IndicatorTable(f, M, M - 1)};
  if (M >= 2) tables.push_back(IndicatorTable(f, M, M - 2));
  PA_ASSIGN_OR_RETURN(std::vector<Shares> ind,
                      EvalSmallRange(e, Flatten(ranks), prep.powers(), tables));
  PaperBids b;
  b.a = ind[0];
  const Shares& sec = M >= 2 ? ind[1] : ind[0];  // the runner-up key
  b.count.assign(M, f.Zero());
  ProductSums local = e.Sums(2 * M);  // utilities at the top two keys
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) {
      b.count[j] = f.Add(b.count[j], b.a[i * M + j]);
      local.Add(i, b.a[i * M + j], u[i][j]);
      local.Add(M + i, sec[i * M + j], u[i][j]);
    }
  }
  // One round: the top-two utilities, fused with the opening for [C_j == 0].
  PA_ASSIGN_OR_RETURN(SmallRangeEval empty_eval,
                      SmallRangeEval::Begin(f, b.count, prep.powers()));
  PA_ASSIGN_OR_RETURN(Engine::FusedResult r1, e.ReduceSums(local, empty_eval.masked()));
  b.empty = empty_eval.Finish(r1.opened, {IndicatorTable(f, M, 0)})[0];
  b.delta.resize(M);
  for (int i = 0; i < M; ++i) {
    b.delta[i] = M >= 2 ? f.Sub(r1.products[i], r1.products[M + i]) : f.Zero();
  }
  return b;
}

// Line 9 (the match test). With open_match_early the one bit is opened into *matched, else
// [match] is returned on shares (fixed-iteration mode).
Result<Fp> PaperMatch(Ctx& c, PrepSupply& prep, const PaperBids& b, bool open_match_early,
                      bool* matched) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int M = c.M;
  if (c.p.match == MatchTest::kExact) {
    // Exact match test: A is a permutation iff no column is empty.
    Fp empties = f.Zero();
    for (const Fp& z : b.empty) empties = f.Add(empties, z);
    PA_ASSIGN_OR_RETURN(std::vector<Shares> mz,
                        EvalSmallRange(e, {empties}, prep.powers(), {IndicatorTable(f, M, 0)}));
    if (open_match_early) {
      PA_ASSIGN_OR_RETURN(std::vector<Fp> m, e.Open({mz[0][0]}, "match"));
      *matched = m[0] == f.One();
    }
    return mz[0][0];
  }
  // Protocol 3: k trials of det(A o X) on shares, combined; only [det != 0] is opened.
  Matrix A(M, Shares(M));
  for (int i = 0; i < M; ++i) {
    for (int j = 0; j < M; ++j) A[i][j] = b.a[i * M + j];
  }
  PA_ASSIGN_OR_RETURN(Fp z, SchwartzZippelCombined(e, A, SzOptions{c.p.sz_trials, c.p.sz_full_field}));
  if (open_match_early) {
    PA_ASSIGN_OR_RETURN(std::vector<bool> nz, OpenIsNonzero(e, {z}, "match"));
    *matched = nz[0];
    return f.Zero();  // unused
  }
  PA_ASSIGN_OR_RETURN(Shares nz, IsNonzeroShared(e, {z}, c.p.kappa));
  return nz[0];
}

// Lines 16-24: inc = min_i delta_i, replaced by eps if some gap is <= 1; p_j += inc where
// C_j > 1. All in original units.
Result<Shares> PaperRaisePrices(Ctx& c, PrepSupply& prep, const Shares& prices,
                                const PaperBids& b) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int M = c.M;
  Shares extra;
  for (int i = 0; i < M; ++i) extra.push_back(f.Sub(f.One(), b.delta[i]));  // [1 - d < 0]
  for (int j = 0; j < M; ++j) extra.push_back(f.Sub(f.One(), b.count[j]));  // [1 - C < 0]
  Shares lt;
  PA_ASSIGN_OR_RETURN(Matrix dranks, PairwiseRanks(e, {b.delta}, Extremum::kMin, c.diff_bits,
                                                   prep.ltz(), extra, &lt));
  Fp small_gaps = f.Zero();  // number of i with delta_i <= 1
  for (int i = 0; i < M; ++i) small_gaps = f.Add(small_gaps, f.Sub(f.One(), lt[i]));
  Shares sr_in = dranks[0];
  sr_in.push_back(small_gaps);
  PA_ASSIGN_OR_RETURN(std::vector<Shares> sr,
                      EvalSmallRange(e, sr_in, prep.powers(),
                                     {IndicatorTable(f, M, M - 1), IndicatorTable(f, M, 0)}));
  const Fp any_small = f.Sub(f.One(), sr[1][M]);
  // Round A: min = sum onehot * delta; g_j = gt_j * any_small.
  ProductSums local_a = e.Sums(1 + M);
  for (int i = 0; i < M; ++i) local_a.Add(0, sr[0][i], b.delta[i]);
  for (int j = 0; j < M; ++j) local_a.Add(1 + j, lt[M + j], any_small);
  PA_ASSIGN_OR_RETURN(Shares ra_out, e.ReshareSums(local_a));
  const Fp min_delta = ra_out[0];
  // Round B: p_j += gt_j * min - g_j * min + g_j * eps.
  Shares la, ra;
  for (int j = 0; j < M; ++j) {
    la.push_back(lt[M + j]); ra.push_back(min_delta);
    la.push_back(ra_out[1 + j]); ra.push_back(min_delta);
  }
  PA_ASSIGN_OR_RETURN(Shares rb, e.Mul(la, ra));
  const Fp eps = f.FromInt(c.p.epsilon);
  Shares out(M);
  for (int j = 0; j < M; ++j) {
    out[j] = f.Add(f.Sub(f.Add(prices[j], rb[2 * j]), rb[2 * j + 1]), f.Mul(ra_out[1 + j], eps));
  }
  return out;
}

// One iteration of Protocol 2 on shares; the plaintext reference PlainPaper (auction_plain.cc)
// makes the same decisions and explains why the result is an exact optimum.
Result<PaperStep> PaperIteration(Ctx& c, PrepSupply& prep, const Shares& prices,
                                 bool open_match_early, bool* matched,
                                 std::vector<std::vector<std::vector<int64_t>>>* revealed_noise) {
  PA_ASSIGN_OR_RETURN(Shares rho, PaperNoise(c, prep, revealed_noise));
  PA_ASSIGN_OR_RETURN(PaperBids bids, PaperBid(c, prep, prices, rho));
  PaperStep step;
  PA_ASSIGN_OR_RETURN(step.match, PaperMatch(c, prep, bids, open_match_early, matched));
  step.a = std::move(bids.a);
  if (open_match_early && *matched) return step;
  PA_ASSIGN_OR_RETURN(step.new_prices, PaperRaisePrices(c, prep, prices, bids));
  return step;
}

}  // namespace

Result<Matrix> RunPaper(Ctx& c, int* iterations,
                        std::vector<std::vector<std::vector<int64_t>>>* revealed_noise) {
  Engine& e = c.e;
  const Field& f = c.f;
  const int M = c.M;
  PrepSupply prep(e, c.p.variants.squares, c.diff_bits, c.p.kappa, M, PaperLtzPerIter(M),
                  PaperPowersPerIter(M),
                  static_cast<size_t>(M) * M, c.p.perturbation_bits);
  Shares prices(M, f.Zero());
  const int fixed = c.p.fixed_iterations;
  if (fixed == 0) {
    for (int it = 0;; ++it) {
      if (it >= c.p.max_iterations) {
        return Status::ResourceExhausted("iteration cap of " + std::to_string(c.p.max_iterations) +
                                         " reached");
      }
      c.Preparing(it + 1);
      PA_RETURN_IF_ERROR(prep.Ensure(c.p.max_iterations - it));
      c.Began(it + 1);
      bool matched = false;
      PA_ASSIGN_OR_RETURN(PaperStep step, PaperIteration(c, prep, prices, true, &matched, revealed_noise));
      if (matched) {
        *iterations = it + 1;
        Matrix A(M, Shares(M));
        for (int i = 0; i < M; ++i) {
          for (int j = 0; j < M; ++j) A[i][j] = step.a[i * M + j];
        }
        return A;
      }
      prices = std::move(step.new_prices);
    }
  }
  // Fixed-iteration mode: accumulate the first matching A, freeze the prices once matched.
  Matrix A(M, Shares(M, f.Zero()));
  Fp finished = f.Zero();
  for (int it = 0; it < fixed; ++it) {
    c.Preparing(it + 1);
    PA_RETURN_IF_ERROR(prep.Ensure(fixed - it));
    c.Began(it + 1);
    bool unused = false;
    PA_ASSIGN_OR_RETURN(PaperStep step, PaperIteration(c, prep, prices, false, &unused, revealed_noise));
    PA_ASSIGN_OR_RETURN(Shares nm, e.Mul({f.Sub(f.One(), finished)}, {step.match}));
    const Fp newly = nm[0];  // matched now, not before
    const Fp still = f.Sub(f.Sub(f.One(), finished), newly);  // 1 - finished'
    Shares lhs, rhs;
    for (int k = 0; k < M * M; ++k) { lhs.push_back(newly); rhs.push_back(step.a[k]); }
    for (int j = 0; j < M; ++j) { lhs.push_back(still); rhs.push_back(f.Sub(step.new_prices[j], prices[j])); }
    PA_ASSIGN_OR_RETURN(Shares r, e.Mul(lhs, rhs));
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < M; ++j) A[i][j] = f.Add(A[i][j], r[i * M + j]);
    }
    for (int j = 0; j < M; ++j) prices[j] = f.Add(prices[j], r[M * M + j]);
    finished = f.Add(finished, newly);
  }
  PA_ASSIGN_OR_RETURN(std::vector<Fp> fin, e.Open({finished}, "finished"));
  if (fin[0] != f.One()) {
    return Status::ResourceExhausted("auction not finished within the fixed " +
                                     std::to_string(fixed) + " iterations");
  }
  *iterations = fixed;
  return A;
}

}  // namespace privauction::internal
