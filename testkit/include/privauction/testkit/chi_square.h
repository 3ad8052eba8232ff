// Chi-square statistics for the distribution tests of shares, masks and random values.
// Header-only; for tests only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace privauction::testkit {

// Pearson's X^2 of `counts` (total draws `total`) against the uniform distribution over the
// cells: chi^2(cells - 1) under H0.
inline double ChiSquareUniform(const std::vector<uint64_t>& counts, uint64_t total) {
  const double expected = static_cast<double>(total) / static_cast<double>(counts.size());
  double chi2 = 0;
  for (uint64_t c : counts) {
    const double d = static_cast<double>(c) - expected;
    chi2 += d * d / expected;
  }
  return chi2;
}

// Two samples of equal size: X^2 = sum (a - b)^2 / (a + b), chi^2(cells - 1) under H0.
inline double ChiSquareTwoSample(const std::vector<uint64_t>& a, const std::vector<uint64_t>& b) {
  double chi2 = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double s = static_cast<double>(a[i] + b[i]);
    if (s == 0) continue;
    const double d = static_cast<double>(a[i]) - static_cast<double>(b[i]);
    chi2 += d * d / s;
  }
  return chi2;
}

}  // namespace privauction::testkit
