#include "privauction/comparison.h"

#include <string>

#include "privauction/arith.h"

namespace privauction {

namespace {

u128 LowBits(u128 x, int m) { return m >= 128 ? x : (x & ((static_cast<u128>(1) << m) - 1)); }
bool BitOf(u128 x, int i) { return ((x >> i) & 1) != 0; }

}  // namespace

Status CheckComparisonParams(const Field& f, const ComparisonParams& params) {
  if (params.ell < 2 || params.ell > 100) {
    return Status::InvalidArgument("comparison bit length ell must be in [2, 100], got " +
                                   std::to_string(params.ell));
  }
  if (params.kappa < 1 || params.kappa > 100) {
    return Status::InvalidArgument("statistical security kappa must be in [1, 100], got " +
                                   std::to_string(params.kappa));
  }
  return f.CheckComparisonParams(params.ell, params.kappa);
}

Result<Shares> RandomBits(Engine& e, size_t count) {
  PA_ASSIGN_OR_RETURN(Preprocessed pre, Preprocess(e, {MaskShape{count, 1, 1}}, {}));
  return std::move(pre.masks[0].bits);
}

Result<MaskBatch> PrepareMasks(Engine& e, size_t count, int low_bits, int high_bits) {
  PA_ASSIGN_OR_RETURN(Preprocessed pre,
                      Preprocess(e, {MaskShape{count, low_bits, high_bits}}, {}));
  return std::move(pre.masks[0]);
}

Result<MaskBatch> PrepareLtzMasks(Engine& e, size_t count, int bits, int kappa) {
  return PrepareMasks(e, count, bits - 1, kappa + 1);
}

Result<Shares> BitLessThanPublic(Engine& e, const std::vector<u128>& c, const Shares& rbits,
                                 int m) {
  const Field& f = e.field();
  const size_t n = c.size();
  if (rbits.size() != n * static_cast<size_t>(m)) {
    return Status::InvalidArgument("BitLessThanPublic: bit count mismatch");
  }
  // Per instance, blocks from least to most significant: (G, E) = ([c < r] on the block,
  // [c == r] on the block). Leaves are linear in r_i since c is public.
  std::vector<Shares> g(n, Shares(m)), eq(n, Shares(m));
  for (size_t k = 0; k < n; ++k) {
    for (int i = 0; i < m; ++i) {
      const Fp r = rbits[k * m + i];
      if (BitOf(c[k], i)) {
        g[k][i] = f.Zero();
        eq[k][i] = r;
      } else {
        g[k][i] = r;
        eq[k][i] = f.Sub(f.One(), r);
      }
    }
  }
  size_t width = static_cast<size_t>(m);
  while (width > 1) {
    const size_t pairs = width / 2;
    const bool last = (width + 1) / 2 == 1;
    // Combine (lo, hi) into (G_hi + E_hi * G_lo, E_hi * E_lo).
    Shares lhs, rhs;
    lhs.reserve(n * pairs * 2);
    rhs.reserve(n * pairs * 2);
    for (size_t k = 0; k < n; ++k) {
      for (size_t j = 0; j < pairs; ++j) {
        lhs.push_back(eq[k][2 * j + 1]);
        rhs.push_back(g[k][2 * j]);
        if (!last) {
          lhs.push_back(eq[k][2 * j + 1]);
          rhs.push_back(eq[k][2 * j]);
        }
      }
    }
    PA_ASSIGN_OR_RETURN(Shares prod, e.Mul(lhs, rhs));
    size_t idx = 0;
    const size_t next_width = (width + 1) / 2;
    for (size_t k = 0; k < n; ++k) {
      Shares ng(next_width), ne(next_width);
      for (size_t j = 0; j < pairs; ++j) {
        ng[j] = f.Add(g[k][2 * j + 1], prod[idx++]);
        if (!last) ne[j] = prod[idx++];
      }
      if (width % 2 == 1) {
        ng[pairs] = g[k][width - 1];
        ne[pairs] = eq[k][width - 1];
      }
      g[k] = std::move(ng);
      eq[k] = std::move(ne);
    }
    width = next_width;
  }
  Shares out(n);
  for (size_t k = 0; k < n; ++k) out[k] = g[k][0];
  return out;
}

Result<Shares> ProductTree(Engine& e, Shares values, size_t width) {
  if (width == 0) return Status::InvalidArgument("ProductTree: empty product");
  const size_t n = values.size() / width;
  if (n * width != values.size()) return Status::InvalidArgument("ProductTree: ragged input");
  while (width > 1) {
    const size_t pairs = width / 2, next_width = (width + 1) / 2;
    Shares lhs, rhs;
    lhs.reserve(n * pairs);
    rhs.reserve(n * pairs);
    for (size_t k = 0; k < n; ++k) {
      for (size_t j = 0; j < pairs; ++j) {
        lhs.push_back(values[k * width + 2 * j]);
        rhs.push_back(values[k * width + 2 * j + 1]);
      }
    }
    PA_ASSIGN_OR_RETURN(Shares prod, e.Mul(lhs, rhs));
    Shares next(n * next_width);
    for (size_t k = 0; k < n; ++k) {
      for (size_t j = 0; j < pairs; ++j) next[k * next_width + j] = prod[k * pairs + j];
      if (width % 2 == 1) next[k * next_width + pairs] = values[k * width + width - 1];
    }
    values = std::move(next);
    width = next_width;
  }
  return values;
}

Result<Shares> LessThanZero(Engine& e, const Shares& x, int bits, MaskPool& masks) {
  const Field& f = e.field();
  const int m = bits - 1;
  const MaskBatch& mb = masks.batch();
  if (mb.low_bits != m) return Status::InvalidArgument("LessThanZero: mask shape mismatch");
  size_t first = 0;
  if (!masks.Take(x.size(), &first)) return Status::Internal("LessThanZero: mask pool exhausted");
  // b = 2^(bits-1) + x is in [0, 2^bits); c = b + r is opened (statistically hidden by r).
  const Fp offset = f.PowerOfTwo(m);
  Shares masked(x.size());
  for (size_t k = 0; k < x.size(); ++k) masked[k] = f.Add(f.Add(x[k], offset), mb.full[first + k]);
  PA_ASSIGN_OR_RETURN(std::vector<Fp> c, e.OpenMasked(masked));
  std::vector<u128> c_low(x.size());
  for (size_t k = 0; k < x.size(); ++k) c_low[k] = LowBits(c[k].v, m);
  Shares rbits(mb.bits.begin() + first * m, mb.bits.begin() + (first + x.size()) * m);
  // u = [c' < r'] corrects the wrap-around of (c mod 2^m) - r'.
  PA_ASSIGN_OR_RETURN(Shares u, BitLessThanPublic(e, c_low, rbits, m));
  // [b mod 2^m] = c' - r' + 2^m u;  top bit of b = (b - b mod 2^m) / 2^m;  x < 0 iff top = 0.
  const Fp inv_2m = f.Inv(offset);
  Shares out(x.size());
  for (size_t k = 0; k < x.size(); ++k) {
    const Fp b = f.Add(x[k], offset);
    Fp mod = f.Sub(f.FromU128(c_low[k]), mb.low[first + k]);
    mod = f.Add(mod, f.Mul(offset, u[k]));
    const Fp top = f.Mul(f.Sub(b, mod), inv_2m);
    out[k] = f.Sub(f.One(), top);
  }
  return out;
}

Result<Shares> LessThan(Engine& e, const Shares& a, const Shares& b, const ComparisonParams& p) {
  if (a.size() != b.size()) return Status::InvalidArgument("LessThan: operand sizes differ");
  PA_RETURN_IF_ERROR(CheckComparisonParams(e.field(), p));
  PA_ASSIGN_OR_RETURN(MaskBatch mb, PrepareLtzMasks(e, a.size(), p.ell + 1, p.kappa));
  MaskPool pool(std::move(mb));
  return LessThanZero(e, SubShares(e.field(), a, b), p.ell + 1, pool);
}

Result<Shares> EqualZero(Engine& e, const Shares& x, int bits, int kappa) {
  const Field& f = e.field();
  PA_ASSIGN_OR_RETURN(MaskBatch mb, PrepareMasks(e, x.size(), bits, kappa + 1));
  // c = 2^bits + x + r: (c mod 2^bits) == r' exactly when x == 0 (|x| < 2^bits).
  const Fp offset = f.PowerOfTwo(bits);
  Shares masked(x.size());
  for (size_t k = 0; k < x.size(); ++k) masked[k] = f.Add(f.Add(x[k], offset), mb.full[k]);
  PA_ASSIGN_OR_RETURN(std::vector<Fp> c, e.OpenMasked(masked));
  // Per bit: 1 - (c_i xor r_i), which is r_i if c_i = 1 and 1 - r_i otherwise.
  Shares same(x.size() * bits);
  for (size_t k = 0; k < x.size(); ++k) {
    for (int i = 0; i < bits; ++i) {
      const Fp r = mb.bits[k * bits + i];
      same[k * bits + i] = BitOf(c[k].v, i) ? r : f.Sub(f.One(), r);
    }
  }
  return ProductTree(e, std::move(same), static_cast<size_t>(bits));
}

Result<Shares> Equal(Engine& e, const Shares& a, const Shares& b, const ComparisonParams& p) {
  if (a.size() != b.size()) return Status::InvalidArgument("Equal: operand sizes differ");
  PA_RETURN_IF_ERROR(CheckComparisonParams(e.field(), p));
  return EqualZero(e, SubShares(e.field(), a, b), p.ell + 1, p.kappa);
}

}  // namespace privauction
