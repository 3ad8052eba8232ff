// Measurement of the bertsekas epsilon schedule and of the paper algorithm's iteration counts.
// Not built by CMake; compile by hand from the repository root, e.g.
//   g++ -O2 -std=c++20 -I core/include -I tools tools/schedule_study.cc
//       core/src/auction_plain.cc tools/instances.cc build-plain2/core/libprivauction_core.a
//       -lgmp -lcrypto -o /tmp/schedule_study
//
// Part A (bertsekas). Families: ride-share (tight ell_in = 9: distances <= 142) and uniform
// [0, 1e5] (tight ell_in = 18), 30 instances each for m = n = 3, 5, 7, 10, 15, 20, evaluated at
// the tight ell_in and at ell_in = 32 (the product default). Candidates: plain eps = 1, and
// eps_1 = ceil(2^ell_in (M+1) / (start_divisor * M^mpow)), then divided by theta per phase
// (floor, at least 1), each for the plain forward auction ("forward") and with the default
// BertsekasTuning ("tuned": start prices and reverse iterations; tools/tuning_study.cc).
// mpow = 0 is exactly EpsilonSchedule; mpow = 1, 2 are alternative public start values.
// Requirement: median <= 4m and max <= 12m in every (family, m) cell.
//
// Part B (paper): r = 8, cap 5000, eps = 1, 2, 8, ride-share m = 3, 5, 7, 10 and uniform [0, 1e5]
// 5 x 5, 30 instances each, with one fixed perturbation (the old protocol) and with a fresh
// perturbation every iteration.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "instances.h"
#include "privauction/auction_plain.h"
#include "privauction/field.h"

using privauction::EpsilonSchedule;
using privauction::BertsekasTuning;
using privauction::EpsilonScheduleParams;
using privauction::PerturbationsFromSeed;
using privauction::PlainBertsekasWithSchedule;
using privauction::PlainPaper;
using Matrix = std::vector<std::vector<int64_t>>;
using privauction::i128;

namespace {

constexpr int kSizes[] = {3, 5, 7, 10, 15, 20};
constexpr int kNumSizes = 6;
constexpr int kPerCell = 30;
constexpr int kCap = 5'000'000;

struct Family {
  const char* name;
  int ell_in;
  std::vector<Matrix> instances[kNumSizes];
};

struct Stats {
  int median = 0;
  int max = 0;
  double mean = 0;
  int failed = 0;
};

Stats Summarise(std::vector<int> it, int failed) {
  Stats s;
  s.failed = failed;
  if (it.empty()) return s;
  std::sort(it.begin(), it.end());
  s.median = it[it.size() / 2];  // upper median for even counts
  s.max = it.back();
  double sum = 0;
  for (int x : it) sum += x;
  s.mean = sum / static_cast<double>(it.size());
  return s;
}

struct Candidate {
  std::string name;
  int64_t divisor = 0;  // 0: plain eps = 1
  int64_t theta = 0;
  bool tuned = false;  // false: the plain forward auction; true: BertsekasTuning{}
  int mpow = 0;
  std::vector<int64_t> Schedule(int M, int ell) const {
    if (divisor == 0) return {1};
    if (mpow == 0) return EpsilonSchedule(M, ell, EpsilonScheduleParams{divisor, theta}, false);
    i128 den = divisor;
    for (int k = 0; k < mpow; ++k) den *= M;
    const i128 num = (static_cast<i128>(1) << ell) * (M + 1);
    int64_t e = static_cast<int64_t>(std::max<i128>(1, (num + den - 1) / den));
    std::vector<int64_t> out{e};
    while (e > 1) {
      e = std::max<int64_t>(1, e / theta);
      out.push_back(e);
    }
    return out;
  }
};

struct Eval {
  Stats cells[2][kNumSizes];
  bool feasible = true;
  double score = 0;            // sum over the 12 cells of mean / m
  long long total = 0;         // sum of all iterations
  double violation = 0;        // max over cells of max(median / 4m, max / 12m): <= 1 is feasible
};

Stats RunCell(const std::vector<Matrix>& inst, int ell_in, const Candidate& c) {
  std::vector<int> it;
  int failed = 0;
  for (const Matrix& v : inst) {
    const int M = static_cast<int>(std::max(v.size(), v[0].size()));
    const BertsekasTuning plain{false, 0, 0};
    auto r = PlainBertsekasWithSchedule(v, ell_in, c.Schedule(M, ell_in), kCap,
                                        c.tuned ? BertsekasTuning{} : plain);
    if (!r.ok()) {
      ++failed;
      continue;
    }
    it.push_back(r->iterations);
  }
  return Summarise(it, failed);
}

// ell_override = 0: each family's tight ell_in.
Eval Evaluate(const Family (&fams)[2], const Candidate& c, int ell_override) {
  Eval ev;
  for (int f = 0; f < 2; ++f) {
    const int ell = ell_override > 0 ? ell_override : fams[f].ell_in;
    for (int s = 0; s < kNumSizes; ++s) {
      const Stats st = RunCell(fams[f].instances[s], ell, c);
      ev.cells[f][s] = st;
      const int m = kSizes[s];
      if (st.failed > 0 || st.median > 4 * m || st.max > 12 * m) ev.feasible = false;
      ev.score += st.mean / m;
      ev.total += static_cast<long long>(st.mean * static_cast<double>(kPerCell) + 0.5);
      ev.violation = std::max({ev.violation, st.median / (4.0 * m), st.max / (12.0 * m),
                               st.failed > 0 ? 1e9 : 0.0});
    }
  }
  return ev;
}

void PrintHeader() {
  std::printf("%-30s", "schedule");
  for (int f = 0; f < 2; ++f)
    for (int s = 0; s < kNumSizes; ++s) std::printf(" %c m=%-6d", f == 0 ? 'R' : 'U', kSizes[s]);
  std::printf("  feasible score  total\n");
}

void PrintRow(const Candidate& c, const Eval& ev) {
  std::printf("%-30s", c.name.c_str());
  for (int f = 0; f < 2; ++f)
    for (int s = 0; s < kNumSizes; ++s) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%d/%d", ev.cells[f][s].median, ev.cells[f][s].max);
      std::printf(" %-10s", buf);
    }
  std::printf("  %d %8.2f %7lld\n", ev.feasible ? 1 : 0, ev.score, ev.total);
}

std::string Name(int64_t d, int64_t th, bool tuned, int mpow) {
  std::string s = "d=" + std::to_string(d);
  if (mpow == 1) s += "*M";
  if (mpow == 2) s += "*M^2";
  return s + ",th=" + std::to_string(th) + (tuned ? ",tuned" : ",forward");
}

// ---- Part B ---------------------------------------------------------------------------------

struct PaperStats {
  int capped = 0, other = 0;
  std::vector<int> it;
};

void PrintPaper(const char* label, const PaperStats& ps, int total) {
  const Stats st = Summarise(ps.it, 0);
  std::printf("  %-34s capped %2d/%d, other errors %d, finished %2zu: median %4d max %4d\n",
              label, ps.capped, total, ps.other, ps.it.size(), st.median, st.max);
}

void Tally(PaperStats* ps, const privauction::Result<privauction::PlainAuctionResult>& r) {
  if (r.ok()) {
    ps->it.push_back(r->iterations);
  } else if (r.status().code() == privauction::StatusCode::kResourceExhausted) {
    ++ps->capped;
  } else {
    ++ps->other;
  }
}

void PaperStudy(const Family (&fams)[2]) {
  constexpr int kPaperCap = 5000;
  constexpr int kR = 8;
  const int64_t eps_values[] = {1, 2, 8};
  struct Set {
    const char* name;
    int ell;
    int m;
    std::vector<Matrix> inst;
    uint64_t fixed_seed;
  };
  std::vector<Set> sets;
  for (int s = 0; s < 4; ++s) {
    sets.push_back({"ride-share", 9, kSizes[s], fams[0].instances[s],
                    300000u + static_cast<uint64_t>(kSizes[s])});
  }
  sets.push_back({"uniform[0,1e5]", 18, 5, fams[1].instances[1], 310005u});
  std::printf("\n# paper: r = %d, cap %d, 30 instances per set; fixed = one perturbation for the "
              "whole run (old), fresh = a new one every iteration\n",
              kR, kPaperCap);
  for (const Set& set : sets) {
    std::printf("%s %dx%d (ell_in = %d)\n", set.name, set.m, set.m, set.ell);
    for (int64_t eps : eps_values) {
      PaperStats fixed, fresh;
      // fixed: the old study's draws (gen(300000 + m), top 8 bits, instance after instance).
      std::mt19937_64 gen(set.fixed_seed);
      for (size_t k = 0; k < set.inst.size(); ++k) {
        const Matrix& v = set.inst[k];
        Matrix rho(static_cast<size_t>(set.m), std::vector<int64_t>(static_cast<size_t>(set.m)));
        for (auto& row : rho)
          for (auto& x : row) x = static_cast<int64_t>(gen() >> (64 - kR));
        const std::vector<Matrix> repeated(kPaperCap, rho);
        Tally(&fixed, PlainPaper(v, set.ell, repeated, kR, eps, kPaperCap));
        const auto pert = PerturbationsFromSeed(set.m, kR, kPaperCap,
                                                400000u + 1000u * static_cast<uint64_t>(set.m) +
                                                    k + (set.ell == 18 ? 500u : 0u));
        Tally(&fresh, PlainPaper(v, set.ell, pert, kR, eps, kPaperCap));
      }
      const std::string a = "eps=" + std::to_string(eps) + " fixed";
      const std::string b = "eps=" + std::to_string(eps) + " fresh";
      PrintPaper(a.c_str(), fixed, static_cast<int>(set.inst.size()));
      PrintPaper(b.c_str(), fresh, static_cast<int>(set.inst.size()));
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  const bool paper_only = argc > 1 && std::string(argv[1]) == "paper";
  Family fams[2] = {{"ride-share", 9, {}}, {"uniform[0,1e5]", 18, {}}};
  for (int s = 0; s < kNumSizes; ++s) {
    const int m = kSizes[s];
    for (int k = 0; k < kPerCell; ++k) {
      fams[0].instances[s].push_back(
          privauction::sim::RideShareInstance(m, m, 100000u + 1000u * m + k));
      fams[1].instances[s].push_back(
          privauction::sim::UniformInstance(m, m, 0, 100000, 200000u + 1000u * m + k));
    }
  }
  if (paper_only) {
    PaperStudy(fams);
    return 0;
  }
  for (int f = 0; f < 2; ++f) {
    int ell = 2;
    for (int s = 0; s < kNumSizes; ++s)
      for (const auto& v : fams[f].instances[s])
        ell = std::max(ell, privauction::sim::BitsForValues(v));
    std::printf("# %s: BitsForValues over the family = %d, tight ell_in used = %d\n",
                fams[f].name, ell, fams[f].ell_in);
  }

  // ---- Part A ----
  Candidate eps1;
  eps1.name = "eps=1";
  Candidate old_best;
  old_best.divisor = 128;
  old_best.theta = 10;
  old_best.name = "old d=128,th=10,clear";
  const int64_t thetas[] = {2, 3, 4, 6, 8, 10, 16, 32};
  std::vector<Candidate> cands;
  for (int mpow = 0; mpow <= 2; ++mpow)
    for (int keep = 0; keep <= 1; ++keep)  // keep = 1: tuned
      for (int64_t d = 1; d <= 512; d *= 2)
        for (int64_t th : thetas) {
          Candidate c;
          c.divisor = d;
          c.theta = th;
          c.tuned = keep != 0;
          c.mpow = mpow;
          c.name = Name(d, th, c.tuned, mpow);
          cands.push_back(c);
        }
  std::vector<Eval> tight(cands.size()), wide(cands.size());
  for (size_t k = 0; k < cands.size(); ++k) {
    tight[k] = Evaluate(fams, cands[k], 0);
    wide[k] = Evaluate(fams, cands[k], 32);
  }
  const Eval eps1_tight = Evaluate(fams, eps1, 0);
  const Eval old_tight = Evaluate(fams, old_best, 0);
  const Eval old_wide = Evaluate(fams, old_best, 32);

  auto rank = [&](const std::vector<Eval>& evs, auto pred) {
    std::vector<size_t> idx;
    for (size_t k = 0; k < cands.size(); ++k)
      if (pred(cands[k])) idx.push_back(k);
    std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) {
      if (evs[a].feasible != evs[b].feasible) return evs[a].feasible;
      return evs[a].score < evs[b].score;
    });
    return idx;
  };
  auto all = [](const Candidate&) { return true; };

  for (int which = 0; which < 2; ++which) {
    const std::vector<Eval>& evs = which == 0 ? tight : wide;
    std::printf("\n# ===== ell_in = %s =====\n", which == 0 ? "tight (9 | 18)" : "32");
    std::printf("# median/max iterations; R = ride-share, U = uniform[0,1e5]\n");
    PrintHeader();
    if (which == 0) {
      PrintRow(eps1, eps1_tight);
      PrintRow(old_best, old_tight);
    } else {
      PrintRow(old_best, old_wide);
    }
    for (int mpow = 0; mpow <= 2; ++mpow)
      for (int keep = 0; keep <= 1; ++keep) {  // keep = 1: tuned
        const auto idx = rank(evs, [&](const Candidate& c) {
          return c.mpow == mpow && c.tuned == (keep != 0);
        });
        int feasible = 0;
        for (size_t k : idx) feasible += evs[k].feasible ? 1 : 0;
        std::printf("-- mpow=%d %s: %d of %zu feasible; best 5:\n", mpow, keep ? "tuned" : "forward",
                    feasible, idx.size());
        for (size_t r = 0; r < 5 && r < idx.size(); ++r) PrintRow(cands[idx[r]], evs[idx[r]]);
      }
    // Score grid for mpow = 0 (the EpsilonSchedule family), both variants.
    for (int keep = 0; keep <= 1; ++keep) {  // keep = 1: tuned
      std::printf("# score grid, mpow=0 %s (rows: start_divisor, cols: theta; * = feasible)\n%8s",
                  keep ? "tuned" : "forward", "d\\theta");
      for (int64_t th : thetas) std::printf(" %8lld", static_cast<long long>(th));
      std::printf("\n");
      for (int64_t d = 1; d <= 512; d *= 2) {
        std::printf("%8lld", static_cast<long long>(d));
        for (int64_t th : thetas)
          for (size_t k = 0; k < cands.size(); ++k) {
            const Candidate& c = cands[k];
            if (c.mpow == 0 && c.tuned == (keep != 0) && c.divisor == d && c.theta == th)
              std::printf(" %7.2f%c", evs[k].score, evs[k].feasible ? '*' : ' ');
          }
        std::printf("\n");
      }
    }
    // Least violation overall.
    std::vector<size_t> byv(cands.size());
    for (size_t k = 0; k < byv.size(); ++k) byv[k] = k;
    std::sort(byv.begin(), byv.end(),
              [&](size_t a, size_t b) { return evs[a].violation < evs[b].violation; });
    std::printf("# least violation (max over cells of max(median/4m, max/12m))\n");
    for (size_t r = 0; r < 8; ++r)
      std::printf("%3zu %-30s violation=%.3f score=%.2f\n", r + 1, cands[byv[r]].name.c_str(),
                  evs[byv[r]].violation, evs[byv[r]].score);
    PrintHeader();
    for (size_t r = 0; r < 3; ++r) PrintRow(cands[byv[r]], evs[byv[r]]);
  }

  // Best overall at the tight ell_in, and the same candidates at ell_in = 32.
  const auto order = rank(tight, all);
  std::printf("\n# 10 best at the tight ell_in, then the same at ell_in = 32\n");
  PrintHeader();
  for (size_t r = 0; r < 10; ++r) PrintRow(cands[order[r]], tight[order[r]]);
  for (size_t r = 0; r < 10; ++r) PrintRow(cands[order[r]], wide[order[r]]);

  // Hold-out: 100 fresh instances per cell for the 8 best (tight ell_in).
  std::printf("\n# hold-out: 100 fresh instances per cell (other seeds), tight ell_in\n");
  Family fresh[2] = {{"ride-share", 9, {}}, {"uniform[0,1e5]", 18, {}}};
  for (int s = 0; s < kNumSizes; ++s) {
    const int m = kSizes[s];
    for (int k = 0; k < 100; ++k) {
      fresh[0].instances[s].push_back(
          privauction::sim::RideShareInstance(m, m, 900000u + 1000u * m + k));
      fresh[1].instances[s].push_back(
          privauction::sim::UniformInstance(m, m, 0, 100000, 800000u + 1000u * m + k));
    }
  }
  PrintHeader();
  PrintRow(old_best, Evaluate(fresh, old_best, 0));
  for (size_t r = 0; r < 8; ++r) PrintRow(cands[order[r]], Evaluate(fresh, cands[order[r]], 0));

  PaperStudy(fams);
  return 0;
}
