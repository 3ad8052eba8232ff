#include "privauction/preprocessing.h"

#include <algorithm>
#include <string>

namespace privauction {

Status CheckMaskBound(const Engine& e, int value_bits, int high_bits) {
  // Largest opened value: 2^value_bits (offset and input) + 2^(value_bits) * S * 2^high_bits,
  // with S = 2^slack summands in the random integer: below 2^(value_bits + high_bits + slack + 1).
  const int need = value_bits + high_bits + e.RandomIntegerSlackBits() + 1;
  if (need >= e.field().bits()) {
    return Status::InvalidArgument(
        "field too small for masked openings with " + std::to_string(e.parties()) +
        " parties: need p > 2^" + std::to_string(need) + ", p has " +
        std::to_string(e.field().bits()) + " bits (lower ell or kappa, or choose a larger prime)");
  }
  return Status::Ok();
}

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

namespace {

// What a batch of shapes needs from the random pool.
struct BatchCounts {
  size_t bits = 0;   // random bits (square trick), sum of count * low_bits
  size_t ints = 0;   // random high parts, one per mask
  size_t int_bits = 0;  // bits for the high parts (Engine::RandomIntegersFromBits), else 0
  size_t rhos = 0;   // random bases of power tuples
  int high_bits = 1;
  int max_degree = 0;
};

Result<BatchCounts> CountShapes(Engine& e, const std::vector<MaskShape>& mask_shapes,
                                const std::vector<PowerShape>& power_shapes) {
  BatchCounts n;
  int high_bits = 0;
  for (const MaskShape& s : mask_shapes) {
    PA_RETURN_IF_ERROR(CheckMaskBound(e, s.low_bits + 1, s.high_bits));
    if (n.ints > 0 && s.count > 0 && s.high_bits != high_bits) {
      return Status::InvalidArgument("mask shapes of one batch must share high_bits");
    }
    if (s.count > 0) high_bits = s.high_bits;
    n.bits += s.count * static_cast<size_t>(s.low_bits);
    n.ints += s.count;
  }
  for (const PowerShape& s : power_shapes) {
    if (s.degree < 1) return Status::InvalidArgument("power tuples need degree >= 1");
    n.rhos += s.count;
    n.max_degree = std::max(n.max_degree, s.degree);
  }
  if (high_bits != 0) n.high_bits = high_bits;
  if (e.RandomIntegersFromBits()) n.int_bits = n.ints * static_cast<size_t>(n.high_bits);
  return n;
}

// Power chains rho, rho^2, ..., rho^d. Every level doubles the powers each chain has (a chain
// of degree d stops once it has d), so all chains share the rounds.
class PowerChains {
 public:
  PowerChains(const std::vector<PowerShape>& shapes, Shares::const_iterator rhos) {
    for (const PowerShape& s : shapes) {
      for (size_t i = 0; i < s.count; ++i) {
        powers_.push_back(Shares{*rhos++});
        degree_of_.push_back(s.degree);
      }
    }
  }
  int have() const { return have_; }
  // The next level's operands, appended to *lhs and *rhs.
  void Operands(Shares* lhs, Shares* rhs) const {
    for (size_t i = 0; i < powers_.size(); ++i) {
      for (int k = 1; k <= std::min(have_, degree_of_[i] - have_); ++k) {
        lhs->push_back(powers_[i][have_ - 1]);
        rhs->push_back(powers_[i][k - 1]);
      }
    }
  }
  // The next level's products, from prod[offset] on.
  void Apply(const Shares& prod, size_t offset) {
    size_t idx = offset;
    for (size_t i = 0; i < powers_.size(); ++i) {
      for (int k = 1; k <= std::min(have_, degree_of_[i] - have_); ++k) {
        powers_[i].push_back(prod[idx++]);
      }
    }
    have_ *= 2;
  }
  // One PowerTuples per shape, in order.
  std::vector<PowerTuples> Tuples(const std::vector<PowerShape>& shapes) const {
    std::vector<PowerTuples> out;
    size_t pos = 0;
    for (const PowerShape& s : shapes) {
      PowerTuples t;
      t.degree = s.degree;
      t.count = s.count;
      t.powers.reserve(s.count * s.degree);
      for (size_t i = 0; i < s.count; ++i) {
        const Shares& p = powers_[pos++];
        t.powers.insert(t.powers.end(), p.begin(), p.begin() + s.degree);
      }
      out.push_back(std::move(t));
    }
    return out;
  }

 private:
  std::vector<Shares> powers_;  // per rho: its powers so far
  std::vector<int> degree_of_;
  int have_ = 1;
};

// The opened squares u = r^2, with the first power levels in the same rounds.
Result<std::vector<Fp>> OpenSquares(Engine& e, SquareOpening squares, const Shares& r,
                                    PowerChains& chains) {
  Shares lhs, rhs;
  chains.Operands(&lhs, &rhs);
  if (squares == SquareOpening::kDirect) {
    // One round: the local squares r_i^2 opened at degree 2t, with the first power level.
    PA_ASSIGN_OR_RETURN(Engine::FusedResult round_a, e.MulAndOpenProducts(lhs, rhs, r, r));
    chains.Apply(round_a.products, 0);
    return std::move(round_a.opened_products);
  }
  // Round A: r^2 for the square trick, and the first power level.
  Shares lhs_a = r, rhs_a = r;
  lhs_a.insert(lhs_a.end(), lhs.begin(), lhs.end());
  rhs_a.insert(rhs_a.end(), rhs.begin(), rhs.end());
  PA_ASSIGN_OR_RETURN(Shares prod_a, e.Mul(lhs_a, rhs_a));
  Shares sq(prod_a.begin(), prod_a.begin() + r.size());
  chains.Apply(prod_a, r.size());
  // Round B: open the squares, fused with the second power level.
  lhs.clear();
  rhs.clear();
  chains.Operands(&lhs, &rhs);
  PA_ASSIGN_OR_RETURN(Engine::FusedResult round_b, e.MulAndOpenMasked(lhs, rhs, sq));
  chains.Apply(round_b.products, 0);
  return std::move(round_b.opened);
}

// Square trick: b = (r * u^((p-3)/4) + 1) / 2; redo the (probability 1/p) r = 0 cases.
Result<Shares> BitsFromSquares(Engine& e, const Shares& r, const std::vector<Fp>& opened) {
  const Field& f = e.field();
  Shares bits(r.size());
  std::vector<size_t> zero_squares;
  for (size_t k = 0; k < r.size(); ++k) {
    if (opened[k] == f.Zero()) {
      zero_squares.push_back(k);
    } else {
      bits[k] = BitFromSquare(f, r[k], opened[k]);
    }
  }
  PA_RETURN_IF_ERROR(RedoZeroSquares(e, std::move(zero_squares), &bits));
  return bits;
}

// `count` integers of `width` bits each, sum_i 2^i b_i over bits[offset + k width + i].
Shares IntegersFromBits(const Field& f, const Shares& bits, size_t offset, size_t count,
                        int width) {
  Shares out(count, f.Zero());
  for (size_t k = 0; k < count; ++k) {
    for (int i = 0; i < width; ++i) {
      out[k] = f.Add(out[k], f.Mul(f.PowerOfTwo(i), bits[offset + k * width + i]));
    }
  }
  return out;
}

// One MaskBatch per shape: low = sum_i 2^i b_i from its bits, full = low + 2^low_bits high.
std::vector<MaskBatch> AssembleMasks(const Field& f, const std::vector<MaskShape>& shapes,
                                     const Shares& bits, const Shares& highs) {
  std::vector<MaskBatch> out;
  size_t bit_pos = 0, int_pos = 0;
  for (const MaskShape& s : shapes) {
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
      m.full[k] = f.Add(low, f.Mul(shift, highs[int_pos++]));
    }
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace

Result<Preprocessed> Preprocess(Engine& e, const std::vector<MaskShape>& mask_shapes,
                                const std::vector<PowerShape>& power_shapes,
                                SquareOpening squares) {
  PA_ASSIGN_OR_RETURN(const BatchCounts n, CountShapes(e, mask_shapes, power_shapes));
  // With integers from bits, their bits come first-class from the same square trick.
  const size_t all_bits = n.bits + n.int_bits;
  PA_ASSIGN_OR_RETURN(auto random, e.RandomElementsAndIntegers(
                                       all_bits + n.rhos, n.int_bits > 0 ? 0 : n.ints,
                                       n.high_bits));
  const Shares r(random.first.begin(), random.first.begin() + all_bits);
  PowerChains chains(power_shapes, random.first.cbegin() + all_bits);
  PA_ASSIGN_OR_RETURN(std::vector<Fp> opened, OpenSquares(e, squares, r, chains));
  while (chains.have() < n.max_degree) {
    Shares lhs, rhs;
    chains.Operands(&lhs, &rhs);
    PA_ASSIGN_OR_RETURN(Shares prod, e.Mul(lhs, rhs));
    chains.Apply(prod, 0);
  }
  PA_ASSIGN_OR_RETURN(Shares bits, BitsFromSquares(e, r, opened));
  // Malicious security: the squares behind the bits are checked before any mask made of them
  // hides a value (doc/threat-model.md, "Malicious security"); no rounds in semi-honest mode.
  PA_RETURN_IF_ERROR(e.Verify("preprocessing (random bits)"));
  Preprocessed out;
  if (n.int_bits > 0) random.second = IntegersFromBits(e.field(), bits, n.bits, n.ints, n.high_bits);
  out.masks = AssembleMasks(e.field(), mask_shapes, bits, random.second);
  out.powers = chains.Tuples(power_shapes);
  return out;
}

}  // namespace privauction
