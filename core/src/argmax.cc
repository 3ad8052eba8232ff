#include "privauction/argmax.h"

#include <algorithm>

#include "privauction/arith.h"

namespace privauction {

namespace {

struct Node {
  Fp best;
  Fp second;
  Shares onehot;  // over the positions the node covers, in order
  bool leaf;
};


}  // namespace

// What a merge of A (left) and B (right) compares: c = [A.best wins] always; with the runner-up
// tracked, d1 = [A.second wins over B.best] unless A is a leaf (no second: d1 = 0), and
// d2 = [A.best wins over B.second] unless B is a leaf (d2 = 1). A leaf is a lone input value;
// past the first level only the odd last node of a level can be one, always on the right.
struct MergeKind {
  bool d1;
  bool d2;
  int comparisons() const { return 1 + d1 + d2; }
};
MergeKind KindOf(bool a_leaf, bool b_leaf, bool need_second) {
  return MergeKind{need_second && !a_leaf, need_second && !b_leaf};
}

size_t TournamentComparisons(const std::vector<size_t>& lengths, bool need_second) {
  size_t comparisons = 0;
  for (size_t len : lengths) {
    // Simulate the levels: which nodes are still leaves.
    std::vector<bool> leaf(len, true);
    while (leaf.size() > 1) {
      std::vector<bool> next;
      for (size_t j = 0; j + 1 < leaf.size(); j += 2) {
        comparisons += KindOf(leaf[j], leaf[j + 1], need_second).comparisons();
        next.push_back(false);
      }
      if (leaf.size() % 2 == 1) next.push_back(leaf.back());
      leaf = std::move(next);
    }
  }
  return comparisons;
}

Result<std::vector<ArgBest>> ArgBestTopTwo(Engine& e, const std::vector<Shares>& vectors,
                                           Extremum kind, const ComparisonParams& params) {
  const Field& f = e.field();
  PA_RETURN_IF_ERROR(CheckComparisonParams(f, params));
  for (const Shares& v : vectors) {
    if (v.empty()) return Status::InvalidArgument("argmax of an empty vector");
  }
  const i128 half = static_cast<i128>(1) << (params.ell - 1);
  const Fp sentinel = kind == Extremum::kMax ? f.FromI128(-half) : f.FromI128(half - 1);
  const int bits = params.ell + 1;  // differences of two ell-bit values
  // Count the comparisons of every level in advance, so all masks come from one batch.
  std::vector<size_t> lengths;
  for (const Shares& v : vectors) lengths.push_back(v.size());
  PA_ASSIGN_OR_RETURN(MaskBatch batch, PrepareLtzMasks(e, TournamentComparisons(lengths, true),
                                                       bits, params.kappa));
  MaskPool masks(std::move(batch));
  return TournamentTopTwo(e, vectors, kind, bits, sentinel, masks, true);
}

namespace {

using Level = std::vector<std::vector<Node>>;  // every vector's nodes at one level

// Step 1 of a level, in merge order: the differences whose signs give c = [A.best wins] and,
// for merges of inner nodes, d1 = [A.second wins over B.best] and d2 = [A.best wins over
// B.second]. [x beats-or-ties y] for x on the left and y on the right is 1 - [d < 0] with
// d = x - y (max: x >= y) or d = y - x (min: x <= y).
Shares LevelDifferences(const Field& f, const Level& nodes, bool is_max, bool need_second) {
  auto diff_for = [&](Fp x, Fp y) { return is_max ? f.Sub(x, y) : f.Sub(y, x); };
  Shares diffs;
  for (const auto& v : nodes) {
    for (size_t j = 0; j + 1 < v.size(); j += 2) {
      const Node& a = v[j];
      const Node& b = v[j + 1];
      const MergeKind k = KindOf(a.leaf, b.leaf, need_second);
      diffs.push_back(diff_for(a.best, b.best));
      if (k.d1) diffs.push_back(diff_for(a.second, b.best));
      if (k.d2) diffs.push_back(diff_for(a.best, b.second));
    }
  }
  return diffs;
}

// Step 2, the first multiplication round, per merge: c (A.best - B.best), c times every
// one-hot entry of A and of B, and c d1, c d2.
Result<Shares> MergeProducts(Engine& e, const Level& nodes, const Shares& wins, bool need_second) {
  const Field& f = e.field();
  Shares lhs, rhs;
  size_t w = 0;
  for (const auto& v : nodes) {
    for (size_t j = 0; j + 1 < v.size(); j += 2) {
      const Node& a = v[j];
      const Node& b = v[j + 1];
      const Fp c = wins[w];
      lhs.push_back(c);
      rhs.push_back(f.Sub(a.best, b.best));
      for (const Fp& o : a.onehot) { lhs.push_back(c); rhs.push_back(o); }
      for (const Fp& o : b.onehot) { lhs.push_back(c); rhs.push_back(o); }
      const MergeKind k = KindOf(a.leaf, b.leaf, need_second);
      if (k.d1) { lhs.push_back(c); rhs.push_back(wins[w + 1]); }
      if (k.d2) { lhs.push_back(c); rhs.push_back(wins[w + 1 + k.d1]); }
      w += k.comparisons();
    }
  }
  return e.Mul(lhs, rhs);
}

// Step 3: the next level's nodes. Inner merges with the runner-up tracked take a second
// multiplication round, one inner product of length 4 per merge:
// second = cd1*A.s + (c - cd1)*B.b + (d2 - cd2)*A.b + (1 - c - d2 + cd2)*B.s.
Result<Level> MergeNodes(Engine& e, const Level& nodes, const Shares& wins, const Shares& prod,
                         bool need_second) {
  const Field& f = e.field();
  Level next(nodes.size());
  std::vector<Shares> ip_a, ip_b;
  std::vector<std::pair<size_t, size_t>> ip_target;  // (vector, node) awaiting its runner-up
  size_t p = 0, w = 0;
  for (size_t i = 0; i < nodes.size(); ++i) {
    const auto& v = nodes[i];
    for (size_t j = 0; j + 1 < v.size(); j += 2) {
      const Node& a = v[j];
      const Node& b = v[j + 1];
      const Fp c = wins[w];
      Node merged;
      merged.leaf = false;
      merged.best = f.Add(prod[p++], b.best);
      for (size_t q = 0; q < a.onehot.size(); ++q) merged.onehot.push_back(prod[p++]);
      for (const Fp& o : b.onehot) merged.onehot.push_back(f.Sub(o, prod[p++]));
      const MergeKind k = KindOf(a.leaf, b.leaf, need_second);
      if (a.leaf && b.leaf) {
        // second = the loser = A + B - best (linear).
        merged.second = f.Sub(f.Add(a.best, b.best), merged.best);
      } else if (!need_second) {
        merged.second = f.Zero();  // not tracked
      } else {
        // A leaf's missing runner-up never counts: d1 = 0 for a leaf A, d2 = 1 for a leaf B,
        // which zero its coefficient below.
        const Fp zero = f.Zero(), one = f.One();
        const Fp d2 = k.d2 ? wins[w + 1 + k.d1] : one;
        const Fp cd1 = k.d1 ? prod[p++] : zero;
        const Fp cd2 = k.d2 ? prod[p++] : c;
        ip_a.push_back({cd1, f.Sub(c, cd1), f.Sub(d2, cd2),
                        f.Add(f.Sub(f.Sub(one, c), d2), cd2)});
        ip_b.push_back({a.leaf ? zero : a.second, b.best, a.best, b.leaf ? zero : b.second});
        ip_target.emplace_back(i, next[i].size());
      }
      w += k.comparisons();
      next[i].push_back(std::move(merged));
    }
    if (v.size() % 2 == 1) next[i].push_back(v.back());
  }
  if (!ip_a.empty()) {
    PA_ASSIGN_OR_RETURN(Shares seconds, InnerProducts(e, ip_a, ip_b));
    for (size_t k = 0; k < seconds.size(); ++k) {
      next[ip_target[k].first][ip_target[k].second].second = seconds[k];
    }
  }
  return next;
}

// Every vector's root as an ArgBest (index = sum_j j onehot_j).
std::vector<ArgBest> Roots(const Field& f, Level& nodes) {
  std::vector<ArgBest> out(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    Node& root = nodes[i][0];
    out[i].best = root.best;
    out[i].second = root.second;
    Fp index = f.Zero();
    for (size_t j = 0; j < root.onehot.size(); ++j) {
      index = f.Add(index, f.Mul(f.FromInt(static_cast<int64_t>(j)), root.onehot[j]));
    }
    out[i].index = index;
    out[i].onehot = std::move(root.onehot);
  }
  return out;
}

}  // namespace

Result<std::vector<ArgBest>> TournamentTopTwo(Engine& e, const std::vector<Shares>& vectors,
                                              Extremum kind, int diff_bits, Fp sentinel,
                                              MaskPool& masks, bool need_second,
                                              const Shares& extra_ltz, Shares* extra_out) {
  const Field& f = e.field();
  for (const Shares& v : vectors) {
    if (v.empty()) return Status::InvalidArgument("argmax of an empty vector");
  }
  const bool is_max = kind == Extremum::kMax;
  bool extra_done = extra_ltz.empty();
  if (extra_out != nullptr) extra_out->clear();
  Level nodes(vectors.size());
  for (size_t i = 0; i < vectors.size(); ++i) {
    for (const Fp& x : vectors[i]) nodes[i].push_back(Node{x, sentinel, Shares{f.One()}, true});
  }
  auto unfinished = [](const std::vector<Node>& v) { return v.size() > 1; };
  while (std::any_of(nodes.begin(), nodes.end(), unfinished)) {
    Shares diffs = LevelDifferences(f, nodes, is_max, need_second);
    const size_t own = diffs.size();
    if (!extra_done) diffs.insert(diffs.end(), extra_ltz.begin(), extra_ltz.end());
    PA_ASSIGN_OR_RETURN(Shares lt, LessThanZero(e, diffs, diff_bits, masks));
    if (!extra_done && extra_out != nullptr) extra_out->assign(lt.begin() + own, lt.end());
    extra_done = true;
    lt.resize(own);
    const Shares wins = PublicMinus(f, f.One(), lt);
    PA_ASSIGN_OR_RETURN(Shares prod, MergeProducts(e, nodes, wins, need_second));
    PA_ASSIGN_OR_RETURN(nodes, MergeNodes(e, nodes, wins, prod, need_second));
  }
  if (!extra_done) {  // every vector had length 1: no level ran
    PA_ASSIGN_OR_RETURN(Shares lt, LessThanZero(e, extra_ltz, diff_bits, masks));
    if (extra_out != nullptr) *extra_out = std::move(lt);
  }
  return Roots(f, nodes);
}

size_t PairwiseComparisons(const std::vector<size_t>& lengths) {
  size_t c = 0;
  for (size_t l : lengths) c += l * (l - 1) / 2;
  return c;
}

Result<std::vector<Shares>> PairwiseRanks(Engine& e, const std::vector<Shares>& vectors,
                                          Extremum kind, int diff_bits, MaskPool& masks,
                                          const Shares& extra_ltz, Shares* extra_out) {
  const Field& f = e.field();
  const bool is_max = kind == Extremum::kMax;
  Shares diffs;
  for (const Shares& v : vectors) {
    for (size_t j = 0; j < v.size(); ++j) {
      for (size_t k = j + 1; k < v.size(); ++k) {
        // j beats k iff v_j >= v_k (max) or v_j <= v_k (min): 1 - [diff < 0].
        diffs.push_back(is_max ? f.Sub(v[j], v[k]) : f.Sub(v[k], v[j]));
      }
    }
  }
  diffs.insert(diffs.end(), extra_ltz.begin(), extra_ltz.end());
  PA_ASSIGN_OR_RETURN(Shares lt, LessThanZero(e, diffs, diff_bits, masks));
  std::vector<Shares> ranks(vectors.size());
  size_t idx = 0;
  for (size_t i = 0; i < vectors.size(); ++i) {
    const size_t len = vectors[i].size();
    ranks[i].assign(len, f.Zero());
    for (size_t j = 0; j < len; ++j) {
      for (size_t k = j + 1; k < len; ++k) {
        const Fp lost = lt[idx++];  // 1 iff k beats j
        ranks[i][j] = f.Add(ranks[i][j], f.Sub(f.One(), lost));
        ranks[i][k] = f.Add(ranks[i][k], lost);
      }
    }
  }
  if (extra_out != nullptr) extra_out->assign(lt.begin() + idx, lt.end());
  return ranks;
}

}  // namespace privauction
