// privauction-sim: runs MPC operations (and, later, whole auctions) among N parties in one
// process over the in-memory transport, and prints one JSON object.
//
//   privauction-sim ops --op mul|compare|equal|argmax --parties N [--threshold T] --count K
//                       [--length L] [--seed S] [--ell BITS] [--kappa K]
//                       [--randomness auto|prss|interactive] [--prime P] --json
//
// Exit codes: 0 success, 1 the run failed (or reported mismatches), 2 bad arguments.
#include <malloc.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "sim_ops.h"

namespace {

using privauction::RandomnessMode;

int Usage(const std::string& error) {
  std::fprintf(stderr, "privauction-sim: %s (see privauction-sim --help)\n", error.c_str());
  return 2;
}

const char* kHelp =
    "usage: privauction-sim ops --op mul|compare|equal|argmax --parties N [--threshold T]\n"
    "                           --count K [--length L] [--seed S] [--ell BITS] [--kappa K]\n"
    "                           [--randomness auto|prss|interactive] [--prime P] --json\n";

bool ParseU64(const std::string& s, uint64_t* out) {
  if (s.empty() || s.size() > 19) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  *out = std::stoull(s);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  // Protocol rounds allocate and free multi-megabyte share vectors; keep them on the heap
  // instead of mapping fresh (page-faulting) memory every round.
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) return Usage("missing command");
  if (args[0] == "--help" || args[0] == "-h") {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args[0] != "ops") return Usage("unknown command '" + args[0] + "'");
  privauction::sim::OpsOptions o;
  bool json = false, have_count = false, have_parties = false;
  for (size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--json") {
      json = true;
      continue;
    }
    if (i + 1 >= args.size()) return Usage("option " + a + " needs a value");
    const std::string v = args[++i];
    uint64_t n = 0;
    auto number = [&](const char* name) {
      if (!ParseU64(v, &n)) {
        Usage(std::string(name) + " needs a non-negative integer, got '" + v + "'");
        return false;
      }
      return true;
    };
    if (a == "--op") {
      o.op = v;
    } else if (a == "--parties") {
      if (!number("--parties")) return 2;
      o.parties = static_cast<int>(std::min<uint64_t>(n, 1000));
      have_parties = true;
    } else if (a == "--threshold") {
      if (!number("--threshold")) return 2;
      o.threshold = static_cast<int>(std::min<uint64_t>(n, 1000));
    } else if (a == "--count") {
      if (!number("--count")) return 2;
      o.count = n;
      have_count = true;
    } else if (a == "--length") {
      if (!number("--length")) return 2;
      o.length = n;
    } else if (a == "--seed") {
      if (!number("--seed")) return 2;
      o.seed = n;
    } else if (a == "--ell") {
      if (!number("--ell")) return 2;
      o.ell = static_cast<int>(std::min<uint64_t>(n, 1000));
    } else if (a == "--kappa") {
      if (!number("--kappa")) return 2;
      o.kappa = static_cast<int>(std::min<uint64_t>(n, 1000));
    } else if (a == "--randomness") {
      if (v == "auto") o.randomness = RandomnessMode::kAuto;
      else if (v == "prss") o.randomness = RandomnessMode::kPrss;
      else if (v == "interactive") o.randomness = RandomnessMode::kInteractive;
      else return Usage("--randomness must be auto, prss or interactive");
    } else if (a == "--prime") {
      o.prime = v;
    } else {
      return Usage("unknown option '" + a + "'");
    }
  }
  if (o.op.empty()) return Usage("--op is required");
  if (!have_parties) return Usage("--parties is required");
  if (!have_count) return Usage("--count is required");
  if (!json) return Usage("--json is required (the only output format)");
  auto r = privauction::sim::RunOps(o);
  if (!r.ok()) {
    const auto code = r.status().code();
    std::fprintf(stderr, "privauction-sim: %s\n", r.status().message().c_str());
    return code == privauction::StatusCode::kInvalidArgument ? 2 : 1;
  }
  std::cout << r->dump() << "\n";
  return (*r)["mismatches"].get<uint64_t>() == 0 ? 0 : 1;
}
