#include "privauction/preprocessing.h"

#include <algorithm>

#include "privauction/comparison.h"

namespace privauction {

Fp BitFromSquare(const Field& f, Fp r, Fp u) {
  const Fp inv2 = Fp{(f.modulus() + 1) / 2};  // 2^-1 for odd p
  return f.Mul(f.Add(f.Mul(r, f.PowP34(u)), f.One()), inv2);
}

Status RedoZeroSquares(Engine& e, std::vector<size_t> todo, Shares* bits) {
  const Field& f = e.field();
  while (!todo.empty()) {
    PA_ASSIGN_OR_RETURN(Shares r, e.Random(todo.size()));
    PA_ASSIGN_OR_RETURN(Shares sq, e.Mul(r, r));
    PA_ASSIGN_OR_RETURN(std::vector<Fp> u, e.OpenMasked(sq));
    std::vector<size_t> again;
    for (size_t i = 0; i < todo.size(); ++i) {
      if (u[i] == f.Zero()) {
        again.push_back(todo[i]);
      } else {
        (*bits)[todo[i]] = BitFromSquare(f, r[i], u[i]);
      }
    }
    todo = std::move(again);
  }
  return Status::Ok();
}

Result<Preprocessed> Preprocess(Engine& e, const std::vector<MaskShape>& mask_shapes,
                                const std::vector<PowerShape>& power_shapes,
                                SquareOpening squares) {
  const Field& f = e.field();
  size_t bit_count = 0, int_count = 0, rho_count = 0;
  int high_bits = 0;
  for (const MaskShape& s : mask_shapes) {
    PA_RETURN_IF_ERROR(CheckMaskBound(e, s.low_bits + 1, s.high_bits));
    if (int_count > 0 && s.count > 0 && s.high_bits != high_bits) {
      return Status::InvalidArgument("mask shapes of one batch must share high_bits");
    }
    if (s.count > 0) high_bits = s.high_bits;
    bit_count += s.count * static_cast<size_t>(s.low_bits);
    int_count += s.count;
  }
  int max_degree = 0;
  for (const PowerShape& s : power_shapes) {
    if (s.degree < 1) return Status::InvalidArgument("power tuples need degree >= 1");
    rho_count += s.count;
    max_degree = std::max(max_degree, s.degree);
  }
  if (high_bits == 0) high_bits = 1;

  PA_ASSIGN_OR_RETURN(auto random,
                      e.RandomElementsAndIntegers(bit_count + rho_count, int_count, high_bits));
  Shares r(random.first.begin(), random.first.begin() + bit_count);
  std::vector<Shares> pw;  // per rho: its powers so far
  std::vector<int> degree_of;
  {
    size_t k = bit_count;
    for (const PowerShape& s : power_shapes) {
      for (size_t i = 0; i < s.count; ++i) {
        pw.push_back(Shares{random.first[k++]});
        degree_of.push_back(s.degree);
      }
    }
  }
  // Power chains advance one level per round; all chains share the rounds. A chain of degree
  // d stops once it has d powers.
  int have = 1;
  auto level_operands = [&](Shares* lhs, Shares* rhs) {
    for (size_t i = 0; i < pw.size(); ++i) {
      const int d = degree_of[i];
      for (int k = 1; k <= std::min(have, d - have); ++k) {
        lhs->push_back(pw[i][have - 1]);
        rhs->push_back(pw[i][k - 1]);
      }
    }
  };
  auto level_apply = [&](const Shares& prod, size_t offset) {
    size_t idx = offset;
    for (size_t i = 0; i < pw.size(); ++i) {
      const int d = degree_of[i];
      for (int k = 1; k <= std::min(have, d - have); ++k) pw[i].push_back(prod[idx++]);
    }
    have *= 2;
  };

  std::vector<Fp> opened_squares;
  Shares lhs, rhs;
  level_operands(&lhs, &rhs);
  if (squares == SquareOpening::kDirect) {
    // One round: the local squares r_i^2 opened at degree 2t, with the first power level.
    Shares local_squares(bit_count), local_level(lhs.size());
    for (size_t k = 0; k < bit_count; ++k) local_squares[k] = f.Mul(r[k], r[k]);
    for (size_t k = 0; k < lhs.size(); ++k) local_level[k] = f.Mul(lhs[k], rhs[k]);
    PA_ASSIGN_OR_RETURN(Engine::FusedResult round_a, e.FusedRound(local_level, {}, local_squares));
    level_apply(round_a.products, 0);
    opened_squares = std::move(round_a.opened_products);
  } else {
    // Round A: r^2 for the square trick, and the first power level.
    Shares lhs_a = r, rhs_a = r;
    lhs_a.insert(lhs_a.end(), lhs.begin(), lhs.end());
    rhs_a.insert(rhs_a.end(), rhs.begin(), rhs.end());
    PA_ASSIGN_OR_RETURN(Shares prod_a, e.Mul(lhs_a, rhs_a));
    Shares sq(prod_a.begin(), prod_a.begin() + bit_count);
    level_apply(prod_a, bit_count);
    // Round B: open the squares, fused with the second power level.
    lhs.clear();
    rhs.clear();
    level_operands(&lhs, &rhs);
    PA_ASSIGN_OR_RETURN(Engine::FusedResult round_b, e.MulAndOpenMasked(lhs, rhs, sq));
    level_apply(round_b.products, 0);
    opened_squares = std::move(round_b.opened);
  }
  while (have < max_degree) {
    lhs.clear();
    rhs.clear();
    level_operands(&lhs, &rhs);
    PA_ASSIGN_OR_RETURN(Shares prod, e.Mul(lhs, rhs));
    level_apply(prod, 0);
  }

  // Square trick: b = (r * u^((p-3)/4) + 1) / 2; redo the (probability 1/p) r = 0 cases.
  Shares bits(bit_count);
  std::vector<size_t> zero_squares;
  for (size_t k = 0; k < bit_count; ++k) {
    if (opened_squares[k] == f.Zero()) {
      zero_squares.push_back(k);
    } else {
      bits[k] = BitFromSquare(f, r[k], opened_squares[k]);
    }
  }
  PA_RETURN_IF_ERROR(RedoZeroSquares(e, std::move(zero_squares), &bits));

  Preprocessed out;
  size_t bit_pos = 0, int_pos = 0;
  for (const MaskShape& s : mask_shapes) {
    MaskBatch m;
    m.low_bits = s.low_bits;
    m.high_bits = s.high_bits;
    m.count = s.count;
    m.bits.assign(bits.begin() + bit_pos, bits.begin() + bit_pos + s.count * s.low_bits);
    bit_pos += s.count * s.low_bits;
    m.low.assign(s.count, f.Zero());
    m.full.assign(s.count, f.Zero());
    const Fp shift = f.PowerOfTwo(s.low_bits);
    for (size_t k = 0; k < s.count; ++k) {
      Fp low = f.Zero();
      for (int i = 0; i < s.low_bits; ++i) {
        low = f.Add(low, f.Mul(f.PowerOfTwo(i), m.bits[k * s.low_bits + i]));
      }
      m.low[k] = low;
      m.full[k] = f.Add(low, f.Mul(shift, random.second[int_pos++]));
    }
    out.masks.push_back(std::move(m));
  }
  size_t rho_pos = 0;
  for (const PowerShape& s : power_shapes) {
    PowerTuples t;
    t.degree = s.degree;
    t.count = s.count;
    t.powers.reserve(s.count * s.degree);
    for (size_t i = 0; i < s.count; ++i) {
      const Shares& p = pw[rho_pos++];
      t.powers.insert(t.powers.end(), p.begin(), p.begin() + s.degree);
    }
    out.powers.push_back(std::move(t));
  }
  return out;
}

}  // namespace privauction
