#include "instances.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

namespace privauction::sim {
namespace {

// Uniform in [0, span] (span may be UINT64_MAX), unbiased, independent of the standard library's
// distribution implementations.
uint64_t UniformUpTo(std::mt19937_64& gen, uint64_t span) {
  if (span == UINT64_MAX) return gen();
  const uint64_t bound = span + 1;
  const uint64_t limit = UINT64_MAX - (UINT64_MAX % bound + 1) % bound;  // accept r <= limit
  uint64_t r = gen();
  while (r > limit) r = gen();
  return r % bound;
}

}  // namespace

std::vector<std::vector<int64_t>> RideShareInstance(int n, int m, uint64_t seed) {
  std::mt19937_64 gen(seed);
  n = std::max(n, 0);
  m = std::max(m, 0);
  auto draw_points = [&gen](int count) {
    std::vector<std::pair<int64_t, int64_t>> pts(static_cast<size_t>(count));
    for (auto& p : pts) {
      p.first = static_cast<int64_t>(UniformUpTo(gen, 100));
      p.second = static_cast<int64_t>(UniformUpTo(gen, 100));
    }
    return pts;
  };
  const auto robots = draw_points(n);
  const auto clients = draw_points(m);
  std::vector<std::vector<int64_t>> v(static_cast<size_t>(n),
                                      std::vector<int64_t>(static_cast<size_t>(m)));
  for (size_t i = 0; i < robots.size(); ++i) {
    for (size_t j = 0; j < clients.size(); ++j) {
      const int64_t dx = robots[i].first - clients[j].first;
      const int64_t dy = robots[i].second - clients[j].second;
      // sqrt is correctly rounded and sqrt(integer) is never exactly k + 0.5: deterministic.
      v[i][j] = std::llround(std::sqrt(static_cast<double>(dx * dx + dy * dy)));
    }
  }
  return v;
}

std::vector<std::vector<int64_t>> UniformInstance(int n, int m, int64_t lo, int64_t hi,
                                                  uint64_t seed) {
  if (lo > hi) std::swap(lo, hi);
  std::mt19937_64 gen(seed);
  n = std::max(n, 0);
  m = std::max(m, 0);
  const uint64_t span = static_cast<uint64_t>(hi) - static_cast<uint64_t>(lo);
  std::vector<std::vector<int64_t>> v(static_cast<size_t>(n),
                                      std::vector<int64_t>(static_cast<size_t>(m)));
  for (auto& row : v) {
    for (auto& x : row) {
      x = static_cast<int64_t>(static_cast<uint64_t>(lo) + UniformUpTo(gen, span));
    }
  }
  return v;
}

int BitsForValues(const std::vector<std::vector<int64_t>>& values) {
  int ell = 2;
  for (const auto& row : values) {
    for (const int64_t x : row) {
      // x in [-2^(ell-1), 2^(ell-1)) iff the magnitude bits of x (x >= 0 ? x : ~x) fit in ell-1.
      const uint64_t mag = static_cast<uint64_t>(x >= 0 ? x : ~x);
      const int bits = mag == 0 ? 0 : 64 - __builtin_clzll(mag);
      ell = std::max(ell, bits + 1);
    }
  }
  return ell;
}

}  // namespace privauction::sim
