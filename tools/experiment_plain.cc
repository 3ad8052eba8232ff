// Helper of scripts/experiment (not built by CMake; the script compiles it with g++ against
// build/core/libprivauction_core.a and tools/instances.cc).
//
//   experiment_plain instance --family rideshare|uniform --m M [--n N] --seed S
//       prints {"values": [[...],...]} for the n x m instance (n robots, default n = m; for
//       piping into privauction-sim --input -; the script never prints it).
//   experiment_plain plain --family rideshare|uniform --algorithm bertsekas|paper --m M
//                          --seed S [--epsilon E] [--start S] [--cap C]
//       runs the plaintext reference (PlainBertsekas with the default schedule and the tight
//       ell_in, or with --start S the schedule S, S/10, ..., 1 of privauction-sim --epsilon S;
//       or PlainPaper with r = 8 fresh perturbations from PerturbationsFromSeed(seed))
//       and prints one CSV line: status,iterations   (status ok | cap | error)
//
// The plaintext runs make the same decisions as the MPC protocol; for paper the perturbations
// are drawn from a seeded PRG instead of jointly in MPC, so its iteration counts are
// statistically, not exactly, those of an MPC run.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "instances.h"
#include "privauction/auction_plain.h"

using namespace privauction;
using Matrix = std::vector<std::vector<int64_t>>;

namespace {

const char* Arg(int argc, char** argv, const char* name, const char* def) {
  for (int i = 2; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == name) return argv[i + 1];
  }
  return def;
}

Matrix MakeInstance(const std::string& family, int n, int m, uint64_t seed) {
  if (family == "uniform") return sim::UniformInstance(n, m, 0, 100000, seed);
  return sim::RideShareInstance(n, m, seed);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: experiment_plain instance|plain ...\n");
    return 2;
  }
  const std::string mode = argv[1];
  const std::string family = Arg(argc, argv, "--family", "rideshare");
  const int m = std::atoi(Arg(argc, argv, "--m", "3"));
  const int n = std::atoi(Arg(argc, argv, "--n", std::to_string(m).c_str()));
  const uint64_t seed = std::strtoull(Arg(argc, argv, "--seed", "1"), nullptr, 10);
  if (m < 1 || n < 1 || (family != "rideshare" && family != "uniform")) {
    std::fprintf(stderr, "bad --family, --m or --n\n");
    return 2;
  }
  const Matrix v = MakeInstance(family, n, m, seed);
  if (mode == "instance") {
    std::string out = "{\"values\": [";
    for (size_t i = 0; i < v.size(); ++i) {
      out += i ? ",[" : "[";
      for (size_t j = 0; j < v[i].size(); ++j) {
        if (j) out += ",";
        out += std::to_string(v[i][j]);
      }
      out += "]";
    }
    out += "]}\n";
    std::fputs(out.c_str(), stdout);
    return 0;
  }
  if (mode != "plain") {
    std::fprintf(stderr, "unknown mode\n");
    return 2;
  }
  const std::string algorithm = Arg(argc, argv, "--algorithm", "bertsekas");
  const int64_t eps = std::atoll(Arg(argc, argv, "--epsilon", "1"));
  const int cap = std::atoi(Arg(argc, argv, "--cap", "2000"));
  const int ell = sim::BitsForValues(v);
  Result<PlainAuctionResult> r = Status::InvalidArgument("unknown algorithm");
  const int64_t start = std::atoll(Arg(argc, argv, "--start", "0"));
  if (algorithm == "bertsekas" && start >= 1) {
    // The simulator's --epsilon START schedule: START, START/10, ... (floor, at least 1) to 1.
    std::vector<int64_t> sched;
    for (int64_t e = start;; e = std::max<int64_t>(1, e / 10)) {
      sched.push_back(e);
      if (e == 1) break;
    }
    r = PlainBertsekasWithSchedule(v, ell, sched, cap);
  } else if (algorithm == "bertsekas") {
    r = PlainBertsekas(v, ell, EpsilonScheduleParams{}, cap);
  } else if (algorithm == "paper") {
    const auto pert = PerturbationsFromSeed(m, 8, cap, seed ^ 0x9e3779b97f4a7c15ULL);
    r = PlainPaper(v, ell, pert, 8, eps, cap);
  }
  if (r.ok()) {
    std::printf("ok,%d\n", r.value().iterations);
    return 0;
  }
  const std::string msg = r.status().message();
  if (msg.find("iteration cap") != std::string::npos) {
    std::printf("cap,%d\n", cap);
    return 0;
  }
  std::printf("error,0\n");
  std::fprintf(stderr, "%s\n", msg.c_str());
  return 1;
}
