// Deterministic auction instance generators for tests, the simulator and parameter studies.
//
// These are public test inputs, not secrets: they use std::mt19937_64 seeded from `seed`, with
// their own bounded-integer draw (rejection sampling on the raw 64-bit output) so that the
// instances are identical across standard libraries.
#pragma once

#include <cstdint>
#include <vector>

namespace privauction::sim {

// Ride sharing (the paper's Section VI-A): n robots and m clients at uniformly random integer
// positions (x, y) in {0, ..., 100}^2 (robots first, then clients, x before y);
// v[i][j] = round(Euclidean distance from robot i to client j), in [0, 142]: robots prefer far
// rides. n x m; empty if n < 1 (rows empty if m < 1).
std::vector<std::vector<int64_t>> RideShareInstance(int n, int m, uint64_t seed);

// n x m values uniform in [lo, hi] (inclusive; lo and hi are swapped if lo > hi), row by row.
std::vector<std::vector<int64_t>> UniformInstance(int n, int m, int64_t lo, int64_t hi,
                                                  uint64_t seed);

// The smallest signed bit length ell >= 2 with every value in [-2^(ell-1), 2^(ell-1)).
int BitsForValues(const std::vector<std::vector<int64_t>>& values);

}  // namespace privauction::sim
