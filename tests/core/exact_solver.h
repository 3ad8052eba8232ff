// Independent exact solvers for tests: maximum-weight perfect matching of a square matrix by
// the Hungarian algorithm (shortest augmenting paths with potentials, O(M^3)) and by brute force
// over all permutations. They share no code with the auctions they check.
#pragma once

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "privauction/field.h"

namespace privauction::testing_exact {

using Matrix = std::vector<std::vector<int64_t>>;

// Hungarian algorithm (shortest augmenting paths with potentials), O(M^3), minimising -a.
// Returns the optimum and row_to_col.
inline i128 HungarianMax(const Matrix& a, std::vector<int>* row_to_col) {
  const int M = static_cast<int>(a.size());
  const i128 kInf = static_cast<i128>(1) << 120;
  auto cost = [&](int i, int j) -> i128 { return -static_cast<i128>(a[i - 1][j - 1]); };
  std::vector<i128> u(M + 1, 0), v(M + 1, 0);
  std::vector<int> p(M + 1, 0), way(M + 1, 0);  // p[j]: row matched to column j (1-based)
  for (int i = 1; i <= M; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<i128> minv(M + 1, kInf);
    std::vector<bool> used(M + 1, false);
    do {
      used[j0] = true;
      const int i0 = p[j0];
      i128 delta = kInf;
      int j1 = 0;
      for (int j = 1; j <= M; ++j) {
        if (used[j]) continue;
        const i128 cur = cost(i0, j) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= M; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  row_to_col->assign(M, -1);
  i128 total = 0;
  for (int j = 1; j <= M; ++j) {
    (*row_to_col)[p[j] - 1] = j - 1;
    total += a[p[j] - 1][j - 1];
  }
  return total;
}

inline i128 BruteForceMax(const Matrix& a) {
  const int M = static_cast<int>(a.size());
  std::vector<int> perm(M);
  std::iota(perm.begin(), perm.end(), 0);
  i128 best = 0;
  bool first = true;
  do {
    i128 s = 0;
    for (int i = 0; i < M; ++i) s += a[i][perm[i]];
    if (first || s > best) best = s;
    first = false;
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

// The n x m matrix padded with zero rows and columns to M x M, M = max(n, m): dummy robots and
// dummy tasks worth 0 (the auctions' own padding is not used, so the check stays independent).
inline Matrix PadWithZeros(const Matrix& values) {
  const size_t n = values.size(), m = values[0].size(), M = std::max(n, m);
  Matrix p(M, std::vector<int64_t>(M, 0));
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < m; ++j) p[i][j] = values[i][j];
  }
  return p;
}

// The optimum of an n x m assignment (as many pairs as min(n, m)), by the Hungarian algorithm
// on the zero-padded square.
inline i128 RectangularMax(const Matrix& values) {
  std::vector<int> row_to_col;
  return HungarianMax(PadWithZeros(values), &row_to_col);
}

}  // namespace privauction::testing_exact
