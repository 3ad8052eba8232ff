// Measurement behind the BertsekasTuning defaults (start prices and reverse iterations), on the
// plaintext reference. Not built by CMake; compile by hand from the repository root, e.g.
//   g++ -O2 -std=c++20 -I core/include -I tools tools/tuning_study.cc core/src/auction_plain.cc
//       tools/instances.cc build/core/libprivauction_core.a -lgmp -lcrypto -o /tmp/tuning_study
//   /tmp/tuning_study [sets]        (default 10 sets; 30 reproduces the closing-note figures)
//
// Instances: ride-share and uniform [0, 1e5], m = n = 3, 5, 7, 10, 15, 20, each instance at its
// own tight ell_in (as privauction-sim does). Set r (0-based) of a cell uses the seeds
// base + 100 m + 1 + b + 1000 r, b = 0..29, base = 1000 (ride-share) or 2000 (uniform); set 0
// is exactly the instance set of scripts/experiment. Requirement per set of 30: median <= 4m
// and max <= 12m. Printed per configuration: how many (cell, set) pairs miss it, a score (the
// sum over the 12 cells of mean iterations / m, lower is better), and per cell the median, 90th
// and 99th percentile and maximum over all sets.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "instances.h"
#include "privauction/auction_plain.h"

using privauction::BertsekasTuning;
using privauction::EpsilonScheduleParams;
using Matrix = std::vector<std::vector<int64_t>>;

namespace {

constexpr int kSizes[] = {3, 5, 7, 10, 15, 20};
constexpr int kPerSet = 30;

struct Config {
  std::string name;
  EpsilonScheduleParams schedule;
  BertsekasTuning tuning;
};

struct Instance {
  Matrix v;
  int ell;
};

// cells[family][size][set] = 30 instances.
using Cells = std::vector<std::vector<std::vector<std::vector<Instance>>>>;

Cells MakeCells(int sets) {
  Cells cells(2, std::vector<std::vector<std::vector<Instance>>>(std::size(kSizes)));
  for (int f = 0; f < 2; ++f) {
    for (size_t s = 0; s < std::size(kSizes); ++s) {
      const int m = kSizes[s];
      for (int r = 0; r < sets; ++r) {
        std::vector<Instance> set;
        for (int b = 0; b < kPerSet; ++b) {
          const uint64_t seed = (f == 0 ? 1000u : 2000u) + 100u * m + 1u + b + 1000u * r;
          Matrix v = f == 0 ? privauction::sim::RideShareInstance(m, m, seed)
                            : privauction::sim::UniformInstance(m, m, 0, 100000, seed);
          const int ell = privauction::sim::BitsForValues(v);
          set.push_back({std::move(v), ell});
        }
        cells[f][s].push_back(std::move(set));
      }
    }
  }
  return cells;
}

void Evaluate(const Cells& cells, const Config& c, bool detail) {
  int misses = 0;
  double score = 0;
  std::string line;
  for (int f = 0; f < 2; ++f) {
    for (size_t s = 0; s < std::size(kSizes); ++s) {
      const int m = kSizes[s];
      std::vector<int> all;
      for (const auto& set : cells[f][s]) {
        std::vector<int> it;
        for (const Instance& in : set) {
          auto r = privauction::PlainBertsekas(in.v, in.ell, c.schedule, 1'000'000, c.tuning);
          if (!r.ok()) {
            std::printf("%s: %s\n", c.name.c_str(), r.status().ToString().c_str());
            std::exit(1);
          }
          it.push_back(r->iterations);
        }
        std::sort(it.begin(), it.end());
        const double median = (it[kPerSet / 2 - 1] + it[kPerSet / 2]) / 2.0;
        if (median > 4 * m || it.back() > 12 * m) ++misses;
        all.insert(all.end(), it.begin(), it.end());
      }
      std::sort(all.begin(), all.end());
      double mean = 0;
      for (int x : all) mean += x;
      mean /= static_cast<double>(all.size());
      score += mean / m;
      const size_t n = all.size();
      char buf[96];
      std::snprintf(buf, sizeof buf, "  %c%-2d %3d %3d %3d %3d\n", f == 0 ? 'R' : 'U', m,
                    all[n / 2], all[n * 9 / 10], all[n * 99 / 100], all.back());
      line += buf;
    }
  }
  std::printf("%-44s misses %3d  score %6.2f\n", c.name.c_str(), misses, score);
  if (detail) std::printf("  cell p50 p90 p99 max\n%s", line.c_str());
}

// Rectangular shapes (padding makes identical dummy robots or tasks): mean / max iterations of
// 300 instances per shape.
void RectangularStudy() {
  const std::pair<int, int> shapes[] = {{3, 5}, {3, 10}, {5, 10}, {8, 10}, {5, 15}, {10, 5}, {10, 3}};
  const std::pair<const char*, BertsekasTuning> variants[] = {
      {"plain forward", BertsekasTuning{false, 0, 0}},
      {"default", BertsekasTuning{}},
      {"default, no reverse", BertsekasTuning{true, BertsekasTuning::kAuto, 0}}};
  std::printf("\n# rectangular n x m, 300 instances each: mean / max iterations\n%-10s", "shape");
  for (const auto& v : variants) std::printf(" %22s", v.first);
  std::printf("\n");
  for (int f = 0; f < 2; ++f) {
    for (const auto& [n, m] : shapes) {
      std::printf("%c %2dx%-5d", f == 0 ? 'R' : 'U', n, m);
      for (const auto& v : variants) {
        double total = 0;
        int mx = 0;
        for (int b = 0; b < 300; ++b) {
          const uint64_t seed = 5000u + 100u * m + 7u * n + b;
          const Matrix x = f == 0 ? privauction::sim::RideShareInstance(n, m, seed)
                                  : privauction::sim::UniformInstance(n, m, 0, 100000, seed);
          auto r = privauction::PlainBertsekas(x, privauction::sim::BitsForValues(x), {},
                                               1'000'000, v.second);
          if (!r.ok()) {
            std::printf("%s\n", r.status().ToString().c_str());
            std::exit(1);
          }
          total += r->iterations;
          mx = std::max(mx, r->iterations);
        }
        std::printf(" %15.1f / %4d", total / 300, mx);
      }
      std::printf("\n");
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int sets = argc > 1 ? std::max(1, std::atoi(argv[1])) : 10;
  const Cells cells = MakeCells(sets);
  std::printf("# %d sets of %d instances per cell; misses out of %d (cell, set) pairs\n", sets,
              kPerSet, 12 * sets);
  const BertsekasTuning plain{false, 0, 0};
  constexpr int kAuto = BertsekasTuning::kAuto;
  Evaluate(cells, {"plain forward (session 1 default)", {}, plain}, true);
  Evaluate(cells, {"default (auto by shape)", {}, BertsekasTuning{}}, true);
  // One change at a time from the default, then a small grid of fixed values.
  Evaluate(cells, {"sweeps 2 and reverse_after 12 at every M", {}, BertsekasTuning{true, 2, 12}},
           false);
  Evaluate(cells, {"default, no reverse", {}, BertsekasTuning{true, kAuto, 0}}, false);
  Evaluate(cells, {"default, no sweeps", {}, BertsekasTuning{true, 0, kAuto}}, false);
  Evaluate(cells, {"default, no mean start", {}, BertsekasTuning{false, kAuto, kAuto}}, false);
  Evaluate(cells, {"mean start only", {}, BertsekasTuning{true, 0, 0}}, false);
  for (int sweeps : {0, 1, 2, 3}) {
    for (int t : {4, 6, 8, 12, 16}) {
      for (bool mean : {false, true}) {
        Config c{"sweeps " + std::to_string(sweeps) + ", reverse_after " + std::to_string(t) +
                     (mean ? ", mean" : ""),
                 {}, BertsekasTuning{mean, sweeps, t}};
        Evaluate(cells, c, false);
      }
    }
  }
  for (int64_t d : {64, 128, 256}) {
    for (int64_t th : {6, 8, 10, 12, 16}) {
      Config c{"default tuning, d=" + std::to_string(d) + ", theta=" + std::to_string(th),
               {d, th}, BertsekasTuning{}};
      Evaluate(cells, c, false);
    }
  }
  RectangularStudy();
  return 0;
}
