#include "privauction/arith.h"

#include <cassert>

namespace privauction {

Shares SubShares(const Field& f, const Shares& a, const Shares& b) {
  assert(a.size() == b.size());
  Shares out(a.size());
  for (size_t k = 0; k < a.size(); ++k) out[k] = f.Sub(a[k], b[k]);
  return out;
}

Shares PublicMinus(const Field& f, Fp c, const Shares& a) {
  Shares out(a.size());
  for (size_t k = 0; k < a.size(); ++k) out[k] = f.Sub(c, a[k]);
  return out;
}

Result<Shares> Select(Engine& e, const Shares& cond, const Shares& x, const Shares& y) {
  if (cond.size() != x.size() || x.size() != y.size()) {
    return Status::InvalidArgument("Select: operand sizes differ");
  }
  const Field& f = e.field();
  PA_ASSIGN_OR_RETURN(Shares d, e.Mul(cond, SubShares(f, x, y)));
  return AddShares(f, d, y);
}

Result<Shares> InnerProducts(Engine& e, const std::vector<Shares>& a,
                             const std::vector<Shares>& b) {
  if (a.size() != b.size()) return Status::InvalidArgument("InnerProducts: sizes differ");
  ProductSums local = e.Sums(a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].size() != b[i].size()) return Status::InvalidArgument("InnerProducts: sizes differ");
    for (size_t k = 0; k < a[i].size(); ++k) local.Add(i, a[i][k], b[i][k]);
  }
  return e.ReshareSums(local);
}

}  // namespace privauction
