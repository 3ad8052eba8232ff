// Determinants of shared matrices, the Schwartz-Zippel match test and zero tests. See
// determinant.h for the method, the threat model and the round counts.
#include "privauction/determinant.h"

#include <algorithm>
#include <string>
#include <utility>

#include "privauction/arith.h"
#include "privauction/comparison.h"

namespace privauction {

namespace {

constexpr int kMaxTrials = 64;

int CeilLog2(size_t n) {
  int d = 0;
  while ((size_t{1} << d) < n) ++d;
  return d;
}

int BitLength(u128 v) {
  int b = 0;
  for (; v != 0; v >>= 1) ++b;
  return b;
}

// Bits b of the small Schwartz-Zippel entries: the least b >= 1 with 2^b >= 2m.
int SmallEntryBits(size_t m) { return std::max(1, CeilLog2(2 * m)); }

// Product trees (one per instance, `width` leaves each) advanced one level per call, so that
// their levels ride along in the rounds of other multiplications.
class Trees {
 public:
  Trees(Shares leaves, size_t width)
      : v_(std::move(leaves)), width_(width), n_(width == 0 ? 0 : v_.size() / width) {
    if (n_ == 0) width_ = 1;
  }
  bool done() const { return width_ <= 1; }
  // Appends the products of the next level to `sums` as new outputs (nothing once done).
  void Emit(ProductSums* sums) {
    pending_ = false;
    if (done()) return;
    offset_ = sums->outputs();
    const size_t pairs = width_ / 2;
    for (size_t k = 0; k < n_; ++k) {
      for (size_t j = 0; j < pairs; ++j) {
        sums->Add(sums->NewOutput(), v_[k * width_ + 2 * j], v_[k * width_ + 2 * j + 1]);
      }
    }
    pending_ = true;
  }
  // Takes the reshared products of the level emitted last.
  void Absorb(const Shares& products) {
    if (!pending_) return;
    pending_ = false;
    const size_t pairs = width_ / 2, next_width = (width_ + 1) / 2;
    Shares next(n_ * next_width);
    for (size_t k = 0; k < n_; ++k) {
      for (size_t j = 0; j < pairs; ++j) next[k * next_width + j] = products[offset_ + k * pairs + j];
      if (width_ % 2 == 1) next[k * next_width + pairs] = v_[k * width_ + width_ - 1];
    }
    v_ = std::move(next);
    width_ = next_width;
  }
  // One product per instance, once done().
  const Shares& values() const { return v_; }

 private:
  Shares v_;
  size_t width_;
  size_t n_;
  size_t offset_ = 0;
  bool pending_ = false;
};

// Random bits by the square trick, in steps that share rounds with other work: r random,
// u = r^2 (reshared, then opened), bit = (r * u^((p-3)/4) + 1) / 2. Needs p = 3 mod 4.
class SquareBits {
 public:
  explicit SquareBits(Shares r) : r_(std::move(r)) {}
  size_t count() const { return r_.size(); }
  const Shares& r() const { return r_; }

  void EmitSquares(ProductSums* sums) {
    offset_ = sums->outputs();
    for (const Fp& v : r_) sums->Add(sums->NewOutput(), v, v);
  }
  void TakeSquares(const Shares& products) {
    squares_.assign(products.begin() + offset_, products.begin() + offset_ + count());
  }
  void EmitOpen(Shares* open) {
    offset_ = open->size();
    open->insert(open->end(), squares_.begin(), squares_.end());
  }
  // After the opening. A zero square (r = 0, probability 1/p) is redone with fresh randomness
  // (Random, Mul, OpenMasked: two rounds, three with interactive randomness); `redone` lists the
  // bits that no longer derive from r() (their scalar() is meaningless).
  Status Finish(Engine& e, const std::vector<Fp>& opened, std::vector<size_t>* redone) {
    const Field& f = e.field();
    const Fp inv2 = f.Inv(f.FromInt(2));
    bits_.assign(count(), f.Zero());
    scalar_.assign(count(), f.Zero());
    std::vector<size_t> todo;
    for (size_t k = 0; k < count(); ++k) {
      const Fp u = opened[offset_ + k];
      if (u == f.Zero()) {
        todo.push_back(k);
        continue;
      }
      scalar_[k] = f.PowP34(u);
      bits_[k] = f.Mul(f.Add(f.Mul(r_[k], scalar_[k]), f.One()), inv2);
    }
    *redone = todo;
    PA_RETURN_IF_ERROR(RedoZeroSquares(e, std::move(todo), &bits_));
    return Status::Ok();
  }
  const Shares& bits() const { return bits_; }
  Fp scalar(size_t k) const { return scalar_[k]; }

 private:
  Shares r_, squares_, bits_;
  std::vector<Fp> scalar_;
  size_t offset_ = 0;
};

Status CheckSquareTrick(const Field& f, const char* what) {
  if (f.modulus() % 4 != 3) {
    return Status::FailedPrecondition(std::string(what) +
                                      " needs p = 3 mod 4 (random bits by the square trick)");
  }
  return Status::Ok();
}

// Checks that every matrix is square of one common size; sets *m (0 for an empty batch).
Status CheckMatrices(const std::vector<ShareMatrix>& ms, size_t* m, const char* what) {
  *m = ms.empty() ? 0 : ms[0].size();
  for (size_t b = 0; b < ms.size(); ++b) {
    if (ms[b].size() != *m) {
      return Status::InvalidArgument(std::string(what) + ": matrix " + std::to_string(b) +
                                     " has " + std::to_string(ms[b].size()) + " rows, expected " +
                                     std::to_string(*m));
    }
    for (const Shares& row : ms[b]) {
      if (row.size() != *m) {
        return Status::InvalidArgument(std::string(what) + ": matrix " + std::to_string(b) +
                                       " is not square");
      }
    }
  }
  return Status::Ok();
}

// How the matrices X_b of a determinant batch are formed.
enum class EntryKind {
  kGiven,      // X_b = a[b]
  kHadamard,   // X_b = a[b] o y[b] (entrywise product, in the first round)
  kSmallBits,  // X_b = a[b] o (1 + sum_t 2^t bit_t), bits by the square trick from small_r
};

struct DetJob {
  EntryKind kind = EntryKind::kGiven;
  size_t m = 0;
  const std::vector<ShareMatrix>* a = nullptr;
  std::vector<ShareMatrix> y;  // kHadamard
  int small_bits = 0;          // kSmallBits
  Shares small_r;              // kSmallBits: index ((b * m + i) * m + j) * small_bits + t
  const Shares* scales = nullptr;  // optional: compute [scales[b] * det X_b]
};

// Random elements per interpolation point: L (strictly lower), U (upper with diagonal), the
// helpers w_i and lambda.
size_t PointRandomCount(size_t m) { return m * (m - 1) / 2 + m * (m + 1) / 2 + m + 1; }
size_t CoreRandomCount(size_t count, size_t m) { return count * m * PointRandomCount(m); }

// The randomness of each interpolation point: L unit lower, U upper triangular (dense,
// row-major), the helpers w_i and lambda.
struct PointRandom {
  std::vector<Shares> lo, up;
  Shares w;       // w[p * m + i]
  Shares lambda;  // lambda[p]
};

PointRandom SplitRandomness(const Field& f, size_t points, size_t m, const Fp* rnd) {
  const size_t mm = m * m, per = PointRandomCount(m);
  PointRandom pr{std::vector<Shares>(points, Shares(mm, f.Zero())),
                 std::vector<Shares>(points, Shares(mm, f.Zero())), Shares(points * m),
                 Shares(points)};
  for (size_t p = 0; p < points; ++p) {
    const Fp* r = rnd + p * per;
    for (size_t i = 0; i < m; ++i) {
      pr.lo[p][i * m + i] = f.One();
      for (size_t k = 0; k < i; ++k) pr.lo[p][i * m + k] = *r++;
    }
    for (size_t i = 0; i < m; ++i) {
      for (size_t j = i; j < m; ++j) pr.up[p][i * m + j] = *r++;
    }
    for (size_t i = 0; i < m; ++i) pr.w[p * m + i] = *r++;
    pr.lambda[p] = *r++;
  }
  return pr;
}

// [prod_i w_i (* scale_b)] per point: prod_i d_i^-1 = prod_i w_i / prod_i e_i.
Trees HelperTrees(const DetJob& job, const PointRandom& pr, size_t points) {
  const size_t m = job.m;
  const bool scaled = job.scales != nullptr;
  const size_t width = m + (scaled ? 1 : 0);
  Shares leaves;
  leaves.reserve(points * width);
  for (size_t p = 0; p < points; ++p) {
    leaves.insert(leaves.end(), pr.w.begin() + p * m, pr.w.begin() + (p + 1) * m);
    if (scaled) leaves.push_back((*job.scales)[p / m]);
  }
  return Trees(std::move(leaves), width);
}

// Offsets in round 1's products: R_q at 0 (p * mm each), then e, then the entry products.
struct RoundOneLayout {
  size_t off_e = 0;
  size_t off_x = 0;
};

// Round 1's products: R_q = L_q U_q, e_i = d_i w_i, and X = A o Y (kHadamard) or the
// squares and A o r of the small bits (kSmallBits). The entries of U_q (and of A, for the small
// bits) are left factors shared by several products: malicious mode reduces each one's MAC once.
RoundOneLayout EmitRoundOne(const Field& f, const DetJob& job, const PointRandom& pr,
                            size_t points, SquareBits& sq, ProductSums* sums) {
  const std::vector<ShareMatrix>& a = *job.a;
  const size_t m = job.m;
  std::vector<size_t> fu(points * m * m);  // factor handles of U_q, upper triangle
  for (size_t p = 0; p < points; ++p) {
    size_t* u = fu.data() + p * m * m;
    for (size_t i = 0; i < m; ++i) {
      for (size_t j = i; j < m; ++j) u[i * m + j] = sums->Factor(pr.up[p][i * m + j]);
    }
    for (size_t i = 0; i < m; ++i) {
      for (size_t j = 0; j < m; ++j) {
        const size_t o = sums->NewOutput();
        if (i <= j) sums->AddTerm(o, u[i * m + j], f.One());  // the L[i][i] = 1 term
        for (size_t k = 0; k < i && k <= j; ++k) sums->AddTerm(o, u[k * m + j], pr.lo[p][i * m + k]);
      }
    }
  }
  RoundOneLayout at;
  at.off_e = sums->outputs();
  for (size_t p = 0; p < points; ++p) {
    for (size_t i = 0; i < m; ++i) {
      sums->AddTerm(sums->NewOutput(), fu[p * m * m + i * m + i], pr.w[p * m + i]);
    }
  }
  at.off_x = sums->outputs();
  const size_t nb = static_cast<size_t>(job.small_bits);
  if (job.kind == EntryKind::kHadamard) {
    for (size_t b = 0; b < a.size(); ++b) {
      for (size_t i = 0; i < m; ++i) {
        for (size_t j = 0; j < m; ++j) sums->Add(sums->NewOutput(), a[b][i][j], job.y[b][i][j]);
      }
    }
  } else if (job.kind == EntryKind::kSmallBits) {
    sq.EmitSquares(sums);
    for (size_t b = 0; b < a.size(); ++b) {
      for (size_t i = 0; i < m; ++i) {
        for (size_t j = 0; j < m; ++j) {
          const size_t fa = sums->Factor(a[b][i][j]);
          for (size_t t = 0; t < nb; ++t) {
            sums->AddTerm(sums->NewOutput(), fa, job.small_r[((b * m + i) * m + j) * nb + t]);
          }
        }
      }
    }
  }
  return at;
}

// kSmallBits, round 2: open the squares, then X = A o (1 + sum_t 2^t bit_t), dense row-major.
Result<std::vector<Shares>> SmallBitMatrices(Engine& e, const DetJob& job, SquareBits& sq,
                                             Trees& tree, const Shares& r1, size_t off_x) {
  const Field& f = e.field();
  const std::vector<ShareMatrix>& a = *job.a;
  const size_t m = job.m, mm = m * m, nb = static_cast<size_t>(job.small_bits);
  sq.TakeSquares(r1);
  const size_t off_ar = off_x + sq.count();
  Shares open;
  sq.EmitOpen(&open);
  ProductSums sums = e.Sums(0);
  tree.Emit(&sums);
  PA_ASSIGN_OR_RETURN(Engine::FusedResult r2, e.ReduceSums(sums, open));
  tree.Absorb(r2.products);
  std::vector<size_t> redone;
  PA_RETURN_IF_ERROR(sq.Finish(e, r2.opened, &redone));
  // A o bit = (s * (A o r) + A) / 2, linear in the reshared A o r; a redone bit costs a Mul.
  const Fp inv2 = f.Inv(f.FromInt(2));
  auto entry_of = [&](size_t idx) -> const Fp& {
    const size_t entry = idx / nb, b = entry / mm, i = (entry % mm) / m, j = entry % m;
    return a[b][i][j];
  };
  Shares abit(sq.count());
  for (size_t idx = 0; idx < sq.count(); ++idx) {
    abit[idx] = f.Mul(f.Add(f.Mul(sq.scalar(idx), r1[off_ar + idx]), entry_of(idx)), inv2);
  }
  if (!redone.empty()) {
    Shares lhs, rhs;
    for (size_t idx : redone) {
      lhs.push_back(entry_of(idx));
      rhs.push_back(sq.bits()[idx]);
    }
    PA_ASSIGN_OR_RETURN(Shares prod, e.Mul(lhs, rhs));
    for (size_t k = 0; k < redone.size(); ++k) abit[redone[k]] = prod[k];
  }
  std::vector<Shares> x(a.size(), Shares(mm));
  for (size_t b = 0; b < a.size(); ++b) {
    for (size_t i = 0; i < m; ++i) {
      for (size_t j = 0; j < m; ++j) {
        Fp v = a[b][i][j];
        for (size_t t = 0; t < nb; ++t) {
          const Fp bit_term = abit[((b * m + i) * m + j) * nb + t];
          v = f.Add(v, f.Mul(f.PowerOfTwo(static_cast<int>(t)), bit_term));
        }
        x[b][i * m + j] = v;
      }
    }
  }
  return x;
}

// The matrices X_b, dense row-major (kSmallBits takes round 2).
Result<std::vector<Shares>> EntryMatrices(Engine& e, const DetJob& job, SquareBits& sq,
                                          Trees& tree, const Shares& r1, size_t off_x) {
  if (job.kind == EntryKind::kSmallBits) return SmallBitMatrices(e, job, sq, tree, r1, off_x);
  const std::vector<ShareMatrix>& a = *job.a;
  const size_t m = job.m, mm = m * m;
  std::vector<Shares> x(a.size(), Shares(mm));
  for (size_t b = 0; b < a.size(); ++b) {
    if (job.kind == EntryKind::kHadamard) {
      std::copy(r1.begin() + off_x + b * mm, r1.begin() + off_x + (b + 1) * mm, x[b].begin());
      continue;
    }
    for (size_t i = 0; i < m; ++i) std::copy(a[b][i].begin(), a[b][i].end(), x[b].begin() + i * m);
  }
  return x;
}

// Public part: det(X - lambda_q I) = det(M_q) prod_i w_i / prod_i e_i; interpolate
// g(lambda) = det(X - lambda I) - (-lambda)^m (degree < m) at 0 from the m points. `pub` holds
// the opened M_q, lambda_q and e; `helpers` the shares of prod_i w_i (* scale_b) per point.
Result<Shares> InterpolateAtZero(const Field& f, const DetJob& job, const std::vector<Fp>& pub,
                                 const Shares& helpers) {
  const size_t count = job.a->size(), m = job.m, mm = m * m, points = count * m;
  const Fp* mq = pub.data();
  const Fp* lam = mq + points * mm;
  const Fp* ev = lam + points;
  Shares out(count, f.Zero());
  std::vector<std::vector<Fp>> mat(m, std::vector<Fp>(m));
  for (size_t b = 0; b < count; ++b) {
    const Fp* lb = lam + b * m;
    for (size_t q = 0; q < m; ++q) {
      for (size_t r = q + 1; r < m; ++r) {
        if (lb[q] == lb[r]) {
          return Status::Internal(
              "secure determinant: two random interpolation points coincide (probability "
              "~m^2/p); no retry");
        }
      }
    }
    Fp acc = f.Zero();
    for (size_t q = 0; q < m; ++q) {
      const size_t p = b * m + q;
      Fp prod_e = f.One();
      for (size_t i = 0; i < m; ++i) prod_e = f.Mul(prod_e, ev[p * m + i]);
      if (prod_e == f.Zero()) {
        return Status::Internal(
            "secure determinant: a random diagonal entry or its helper is zero (probability "
            "~2m/p); no retry");
      }
      for (size_t i = 0; i < m; ++i) {
        for (size_t j = 0; j < m; ++j) mat[i][j] = mq[p * mm + i * m + j];
      }
      const Fp det_mq = PublicDeterminant(f, mat);
      if (det_mq == f.Zero()) {
        return Status::Internal(
            "secure determinant: a random interpolation point is an eigenvalue of the matrix "
            "(probability <= m/p); no retry");
      }
      Fp weight = f.One();  // Lagrange weight of lambda_q at 0
      for (size_t r = 0; r < m; ++r) {
        if (r != q) weight = f.Mul(weight, f.Mul(lb[r], f.Inv(f.Sub(lb[r], lb[q]))));
      }
      const Fp coeff = f.Mul(det_mq, f.Inv(prod_e));
      const Fp lead = f.Pow(f.Neg(lb[q]), m);
      // The share of the leading coefficient.
      const Fp scale = job.scales != nullptr ? (*job.scales)[b] : f.One();
      const Fp g = f.Sub(f.Mul(coeff, helpers[p]), f.Mul(lead, scale));
      acc = f.Add(acc, f.Mul(weight, g));
    }
    out[b] = acc;
  }
  return out;
}

// The determinant batch, m >= 1, `rnd` holding CoreRandomCount(count, m) random shares.
// Rounds (PRSS): 1: reshare R_q = L_q U_q, e_i = d_i w_i (and X = A o Y, or the squares and
// A o r of the small bits); [kSmallBits: 2: open the squares]; then reshare M_q; then open
// M_q, lambda, e. The product trees over (w_0, ..., w_{m-1} [, scale]) advance in every round
// and only add rounds beyond that depth.
Result<Shares> DeterminantCore(Engine& e, const DetJob& job, const Fp* rnd) {
  const Field& f = e.field();
  const size_t m = job.m, mm = m * m;
  const size_t points = job.a->size() * m;  // point p = (b, q) = (p / m, p % m)
  const PointRandom pr = SplitRandomness(f, points, m, rnd);
  Trees tree = HelperTrees(job, pr, points);

  // Round 1 (and, for small bits, round 2).
  SquareBits sq(job.kind == EntryKind::kSmallBits ? job.small_r : Shares{});
  ProductSums s1 = e.Sums(0);
  const RoundOneLayout at = EmitRoundOne(f, job, pr, points, sq, &s1);
  tree.Emit(&s1);
  PA_ASSIGN_OR_RETURN(Engine::FusedResult r1, e.ReduceSums(s1));
  tree.Absorb(r1.products);
  const Shares e_shares(r1.products.begin() + at.off_e,
                        r1.products.begin() + at.off_e + points * m);
  PA_ASSIGN_OR_RETURN(std::vector<Shares> x,
                      EntryMatrices(e, job, sq, tree, r1.products, at.off_x));

  // M_q = R_q (X - lambda_q I) = R_q X - lambda_q R_q: one inner product of m + 1 terms per
  // entry, the entries of R_q its left factors.
  ProductSums s3 = e.Sums(0);
  std::vector<size_t> fr(mm);
  for (size_t p = 0; p < points; ++p) {
    const Shares& rq = r1.products;  // R_q at offset p * mm
    const Shares& xb = x[p / m];
    for (size_t k = 0; k < mm; ++k) fr[k] = s3.Factor(rq[p * mm + k]);
    const Fp neg_lambda = f.Neg(pr.lambda[p]);
    for (size_t i = 0; i < m; ++i) {
      for (size_t j = 0; j < m; ++j) {
        const size_t o = s3.NewOutput();
        s3.AddTerm(o, fr[i * m + j], neg_lambda);
        for (size_t k = 0; k < m; ++k) s3.AddTerm(o, fr[i * m + k], xb[k * m + j]);
      }
    }
  }
  tree.Emit(&s3);
  PA_ASSIGN_OR_RETURN(Engine::FusedResult r3, e.ReduceSums(s3));
  tree.Absorb(r3.products);

  // Open M_q, lambda_q and e (all independent of X, see the header).
  Shares open(r3.products.begin(), r3.products.begin() + points * mm);
  open.insert(open.end(), pr.lambda.begin(), pr.lambda.end());
  open.insert(open.end(), e_shares.begin(), e_shares.end());
  ProductSums s4 = e.Sums(0);
  tree.Emit(&s4);
  PA_ASSIGN_OR_RETURN(Engine::FusedResult r4, e.ReduceSums(s4, open));
  tree.Absorb(r4.products);
  while (!tree.done()) {
    ProductSums level = e.Sums(0);
    tree.Emit(&level);
    PA_ASSIGN_OR_RETURN(Shares prod, e.ReshareSums(level));
    tree.Absorb(prod);
  }
  return InterpolateAtZero(f, job, r4.opened, tree.values());
}

}  // namespace

Fp PublicDeterminant(const Field& f, std::vector<std::vector<Fp>> a) {
  const size_t n = a.size();
  Fp det = f.One();
  for (size_t c = 0; c < n; ++c) {
    size_t piv = c;
    while (piv < n && a[piv][c] == f.Zero()) ++piv;
    if (piv == n) return f.Zero();
    if (piv != c) {
      std::swap(a[piv], a[c]);
      det = f.Neg(det);
    }
    det = f.Mul(det, a[c][c]);
    const Fp inv = f.Inv(a[c][c]);
    for (size_t r = c + 1; r < n; ++r) {
      if (a[r][c] == f.Zero()) continue;
      const Fp factor = f.Mul(a[r][c], inv);
      for (size_t k = c; k < n; ++k) a[r][k] = f.Sub(a[r][k], f.Mul(factor, a[c][k]));
    }
  }
  return det;
}

int DeterminantRounds(size_t m) { return m <= 1 ? 0 : std::max(3, CeilLog2(m)); }

int ScaledDeterminantRounds(size_t m) {
  if (m == 0) return 0;
  if (m == 1) return 1;
  return std::max(3, CeilLog2(m + 1));
}

int SchwartzZippelRounds(size_t m, const SzOptions& o) {
  const size_t width = m + (o.trials > 1 ? 1 : 0);
  return std::max(o.full_field_entries ? 3 : 4, CeilLog2(width));
}

int IsNonzeroSharedRounds(const Field& f) { return 4 + CeilLog2(BitLength(f.bits())); }

Result<Shares> SecureDeterminants(Engine& e, const std::vector<ShareMatrix>& matrices) {
  size_t m = 0;
  PA_RETURN_IF_ERROR(CheckMatrices(matrices, &m, "SecureDeterminants"));
  const Field& f = e.field();
  const size_t count = matrices.size();
  if (count == 0) return Shares{};
  if (m == 0) return Shares(count, f.One());
  if (m == 1) {
    Shares out(count);
    for (size_t b = 0; b < count; ++b) out[b] = matrices[b][0][0];
    return out;
  }
  PA_ASSIGN_OR_RETURN(Shares rnd, e.Random(CoreRandomCount(count, m)));
  DetJob job;
  job.kind = EntryKind::kGiven;
  job.m = m;
  job.a = &matrices;
  return DeterminantCore(e, job, rnd.data());
}

Result<Shares> SecureScaledDeterminants(Engine& e, const std::vector<ShareMatrix>& matrices,
                                        const Shares& scales) {
  size_t m = 0;
  PA_RETURN_IF_ERROR(CheckMatrices(matrices, &m, "SecureScaledDeterminants"));
  if (scales.size() != matrices.size()) {
    return Status::InvalidArgument("SecureScaledDeterminants: one scale per matrix");
  }
  const size_t count = matrices.size();
  if (count == 0) return Shares{};
  if (m == 0) return scales;
  if (m == 1) {
    Shares x(count);
    for (size_t b = 0; b < count; ++b) x[b] = matrices[b][0][0];
    return e.Mul(scales, x);
  }
  PA_ASSIGN_OR_RETURN(Shares rnd, e.Random(CoreRandomCount(count, m)));
  DetJob job;
  job.kind = EntryKind::kGiven;
  job.m = m;
  job.a = &matrices;
  job.scales = &scales;
  return DeterminantCore(e, job, rnd.data());
}

Result<std::vector<bool>> OpenIsNonzero(Engine& e, const Shares& x, std::string_view label) {
  if (x.empty()) return std::vector<bool>{};
  const Field& f = e.field();
  PA_ASSIGN_OR_RETURN(Shares r, e.Random(x.size()));
  PA_ASSIGN_OR_RETURN(Shares masked, e.Mul(x, r));
  PA_ASSIGN_OR_RETURN(std::vector<Fp> v, e.Open(masked, label));
  std::vector<bool> out(v.size());
  for (size_t k = 0; k < v.size(); ++k) out[k] = !(v[k] == f.Zero());
  return out;
}

Result<Shares> IsNonzeroShared(Engine& e, const Shares& x, int kappa) {
  const Field& f = e.field();
  const int bits = f.bits();     // K: bits of the first mask
  const int m = BitLength(bits);  // the Hamming distance h <= K has m bits
  PA_RETURN_IF_ERROR(CheckSquareTrick(f, "IsNonzeroShared"));
  const u128 gap = (static_cast<u128>(1) << bits) - f.modulus();
  if (kappa < 1 || kappa > 100) {
    return Status::InvalidArgument("IsNonzeroShared: kappa must be in [1, 100], got " +
                                   std::to_string(kappa));
  }
  if (bits <= kappa || gap > (static_cast<u128>(1) << (bits - kappa))) {
    return Status::FailedPrecondition(
        "IsNonzeroShared needs p > 2^bits(p) (1 - 2^-kappa) (e.g. a Mersenne prime): a mask of "
        "bits(p) random bits must hide x");
  }
  PA_RETURN_IF_ERROR(CheckMaskBound(e, m, kappa));
  if (x.empty()) return Shares{};
  const size_t n = x.size(), per = static_cast<size_t>(bits + m);
  // Malicious mode without PRSS: r' from kappa more verified bits per instance
  // (Engine::RandomIntegersFromBits); `stride` bits per instance.
  const bool int_bits = e.RandomIntegersFromBits();
  const size_t stride = per + (int_bits ? static_cast<size_t>(kappa) : 0);

  // Round 1: reshare r^2; round 2: open r^2 (square trick for all n (K + m) bits).
  PA_ASSIGN_OR_RETURN(auto rnd, e.RandomElementsAndIntegers(n * stride, int_bits ? 0 : n, kappa));
  SquareBits sq(std::move(rnd.first));
  ProductSums sums = e.Sums(0);
  sq.EmitSquares(&sums);
  PA_ASSIGN_OR_RETURN(Shares squares, e.ReshareSums(sums));
  sq.TakeSquares(squares);
  Shares to_open;
  sq.EmitOpen(&to_open);
  PA_ASSIGN_OR_RETURN(std::vector<Fp> u, e.OpenMasked(to_open));
  std::vector<size_t> redone;
  PA_RETURN_IF_ERROR(sq.Finish(e, u, &redone));
  const Shares& rb = sq.bits();  // at k * stride: K bits of r, m of r', then kappa (from bits)

  // Round 3: open c = x + r.
  Shares masked(n);
  for (size_t k = 0; k < n; ++k) {
    Fp v = x[k];
    for (int i = 0; i < bits; ++i) v = f.Add(v, f.Mul(f.PowerOfTwo(i), rb[k * stride + i]));
    masked[k] = v;
  }
  PA_ASSIGN_OR_RETURN(std::vector<Fp> c, e.OpenMasked(masked));

  // Round 4: open d = h + r', h = sum_i (c_i xor r_i) (linear: c is public).
  const Fp shift = f.PowerOfTwo(m);
  for (size_t k = 0; k < n; ++k) {
    Fp high = int_bits ? f.Zero() : rnd.second[k];
    for (int i = 0; int_bits && i < kappa; ++i) {
      high = f.Add(high, f.Mul(f.PowerOfTwo(i), rb[k * stride + per + i]));
    }
    Fp v = f.Mul(shift, high);
    for (int i = 0; i < bits; ++i) {
      const Fp r_i = rb[k * stride + i];
      v = f.Add(v, ((c[k].v >> i) & 1) != 0 ? f.Sub(f.One(), r_i) : r_i);
    }
    for (int i = 0; i < m; ++i) v = f.Add(v, f.Mul(f.PowerOfTwo(i), rb[k * stride + bits + i]));
    masked[k] = v;
  }
  PA_ASSIGN_OR_RETURN(std::vector<Fp> d, e.OpenMasked(masked));

  // [h == 0] = prod_{i < m} (1 - (d_i xor r'_i)): ceil(log2 m) rounds.
  Shares same(n * static_cast<size_t>(m));
  for (size_t k = 0; k < n; ++k) {
    for (int i = 0; i < m; ++i) {
      const Fp r_i = rb[k * stride + bits + i];
      same[k * m + i] = ((d[k].v >> i) & 1) != 0 ? r_i : f.Sub(f.One(), r_i);
    }
  }
  PA_ASSIGN_OR_RETURN(Shares is_zero, ProductTree(e, std::move(same), static_cast<size_t>(m)));
  return PublicMinus(f, f.One(), is_zero);
}

Result<Shares> SchwartzZippelCombinedBatch(Engine& e, const std::vector<ShareMatrix>& as,
                                           const SzOptions& o) {
  if (o.trials < 1 || o.trials > kMaxTrials) {
    return Status::InvalidArgument("SchwartzZippel: trials must be in [1, " +
                                   std::to_string(kMaxTrials) + "]");
  }
  size_t m = 0;
  PA_RETURN_IF_ERROR(CheckMatrices(as, &m, "SchwartzZippel"));
  if (as.empty()) return Shares{};
  if (m == 0) return Status::InvalidArgument("SchwartzZippel: empty assignment matrix");
  const Field& f = e.field();
  const bool small = !o.full_field_entries;
  const int nb = small ? SmallEntryBits(m) : 0;
  if (small) {
    PA_RETURN_IF_ERROR(CheckSquareTrick(f, "SchwartzZippel with small entries"));
    if (nb >= f.bits()) {
      return Status::FailedPrecondition("SchwartzZippel: field too small for small entries");
    }
  }
  const size_t trials = static_cast<size_t>(o.trials), count = as.size() * trials, mm = m * m;
  const bool scaled = trials > 1;
  const size_t n_core = CoreRandomCount(count, m);
  const size_t n_entries = count * mm * (small ? static_cast<size_t>(nb) : 1);
  const size_t n_rho = scaled ? count : 0;
  PA_ASSIGN_OR_RETURN(Shares rnd, e.Random(n_core + n_entries + n_rho));

  std::vector<ShareMatrix> rep;  // instance-major, then trial
  rep.reserve(count);
  for (const ShareMatrix& a : as) {
    for (size_t l = 0; l < trials; ++l) rep.push_back(a);
  }
  DetJob job;
  job.m = m;
  job.a = &rep;
  const Fp* entries = rnd.data() + n_core;
  if (small) {
    job.kind = EntryKind::kSmallBits;
    job.small_bits = nb;
    job.small_r.assign(entries, entries + n_entries);
  } else {
    job.kind = EntryKind::kHadamard;
    job.y.assign(count, ShareMatrix(m, Shares(m)));
    for (size_t b = 0; b < count; ++b) {
      for (size_t i = 0; i < m; ++i) {
        std::copy(entries + b * mm + i * m, entries + b * mm + (i + 1) * m, job.y[b][i].begin());
      }
    }
  }
  Shares rho;
  if (scaled) {
    rho.assign(entries + n_entries, entries + n_entries + n_rho);
    job.scales = &rho;
  }
  PA_ASSIGN_OR_RETURN(Shares dets, DeterminantCore(e, job, rnd.data()));
  Shares out(as.size(), f.Zero());
  for (size_t k = 0; k < as.size(); ++k) {
    for (size_t l = 0; l < trials; ++l) out[k] = f.Add(out[k], dets[k * trials + l]);
  }
  return out;
}

Result<Fp> SchwartzZippelCombined(Engine& e, const ShareMatrix& a, const SzOptions& o) {
  PA_ASSIGN_OR_RETURN(Shares out, SchwartzZippelCombinedBatch(e, {a}, o));
  return out[0];
}

}  // namespace privauction
