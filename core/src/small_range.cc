#include "privauction/small_range.h"

#include <string>

namespace privauction {

namespace {

// Coefficients a_0..a_D of the polynomial through (i, table[i]) for i = 0..D (Newton form,
// then expanded).
std::vector<Fp> Interpolate(const Field& f, const std::vector<Fp>& table) {
  const int n = static_cast<int>(table.size());
  std::vector<Fp> dd = table;  // divided differences, in place
  for (int level = 1; level < n; ++level) {
    const Fp inv = f.Inv(f.FromInt(level));
    for (int i = n - 1; i >= level; --i) dd[i] = f.Mul(f.Sub(dd[i], dd[i - 1]), inv);
  }
  // p(x) = dd[0] + dd[1] x + dd[2] x (x - 1) + ...: expand by Horner from the top.
  std::vector<Fp> coef(n, f.Zero());
  for (int i = n - 1; i >= 0; --i) {
    // coef = coef * (x - i) + dd[i]
    std::vector<Fp> next(n, f.Zero());
    const Fp minus_i = f.Neg(f.FromInt(i));
    for (int d = 0; d < n; ++d) {
      if (coef[d] == f.Zero()) continue;
      if (d + 1 < n) next[d + 1] = f.Add(next[d + 1], coef[d]);
      next[d] = f.Add(next[d], f.Mul(coef[d], minus_i));
    }
    next[0] = f.Add(next[0], dd[i]);
    coef = std::move(next);
  }
  return coef;
}

}  // namespace

std::vector<Fp> IndicatorTable(const Field& f, int degree, int k) {
  std::vector<Fp> t(degree + 1, f.Zero());
  if (k >= 0 && k <= degree) t[k] = f.One();
  return t;
}

Result<SmallRangeEval> SmallRangeEval::Begin(const Field& f, const Shares& x, PowerPool& pool) {
  const int degree = pool.batch().degree;
  size_t first = 0;
  if (!pool.Take(x.size(), &first)) return Status::Internal("power-tuple pool exhausted");
  SmallRangeEval ev(f, degree);
  ev.masked_.resize(x.size());
  ev.powers_.resize(x.size());
  for (size_t k = 0; k < x.size(); ++k) {
    const Fp* p = pool.batch().powers.data() + (first + k) * degree;
    ev.powers_[k] = p;
    ev.masked_[k] = f.Add(x[k], p[0]);
  }
  return ev;
}

std::vector<Shares> SmallRangeEval::Finish(const std::vector<Fp>& opened,
                                           const std::vector<std::vector<Fp>>& tables) const {
  const Field& f = field_;
  const int D = degree_;
  std::vector<std::vector<Fp>> coefs;
  for (const auto& t : tables) {
    coefs.push_back(Interpolate(f, t));
    coefs.back().resize(D + 1, f.Zero());  // memory safety only: callers pass D + 1 entries
  }
  std::vector<Shares> out(tables.size(), Shares(opened.size()));
  std::vector<Fp> b(D + 1);
  for (size_t k = 0; k < opened.size(); ++k) {
    const Fp c = opened[k];
    for (size_t ti = 0; ti < tables.size(); ++ti) {
      // Taylor shift: b = coefficients of f(c + w); then f(c - rho) = sum_l b_l (-rho)^l.
      b = coefs[ti];
      for (int i = 0; i < D; ++i) {
        for (int j = D - 1; j >= i; --j) b[j] = f.Add(b[j], f.Mul(c, b[j + 1]));
      }
      Fp acc = b[0];
      for (int l = 1; l <= D; ++l) {
        const Fp term = f.Mul(b[l], powers_[k][l - 1]);
        acc = (l % 2 == 1) ? f.Sub(acc, term) : f.Add(acc, term);
      }
      out[ti][k] = acc;
    }
  }
  return out;
}

Result<std::vector<Shares>> EvalSmallRange(Engine& e, const Shares& x, PowerPool& pool,
                                           const std::vector<std::vector<Fp>>& tables) {
  for (const auto& t : tables) {
    if (static_cast<int>(t.size()) != pool.batch().degree + 1) {
      return Status::Internal("small-range table of " + std::to_string(t.size()) +
                              " entries for power tuples of degree " +
                              std::to_string(pool.batch().degree));
    }
  }
  PA_ASSIGN_OR_RETURN(SmallRangeEval ev, SmallRangeEval::Begin(e.field(), x, pool));
  PA_ASSIGN_OR_RETURN(std::vector<Fp> opened, e.OpenMasked(ev.masked()));
  return ev.Finish(opened, tables);
}

}  // namespace privauction
