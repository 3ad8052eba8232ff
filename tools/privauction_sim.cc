// privauction-sim: runs MPC operations and whole auctions among N parties in one process over
// the in-memory transport, and prints one JSON object.
//
//   privauction-sim ops --op mul|compare|equal|argmax --parties N [--threshold T] --count K
//                       [--length L] [--seed S] [--ell BITS] [--kappa K]
//                       [--randomness auto|prss|interactive] [--prime P] --json
//   privauction-sim auction --input FILE|- [--algorithm bertsekas|paper] [--helpers H]
//                       [--epsilon E] [--theta T] [--reverse-after T|auto] [--start-sweeps K|auto]
//                       [--mean-start on|off] [--match exact|schwartz-zippel] [--k K]
//                       [--sz-entries small|full] [--max-iterations M] [--fixed-iterations R]
//                       [--seed S] [--ell BITS] [--randomness ...] [--check-reference] --json
//
// Exit codes: 0 success, 1 the run failed (or reported mismatches), 2 bad arguments or input.
#include <malloc.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "sim_auction.h"
#include "sim_party.h"
#include "sim_ops.h"

namespace {

using privauction::RandomnessMode;
using privauction::Status;
using privauction::StatusCode;

const char* kHelp =
    "usage: privauction-sim ops --op mul|compare|equal|argmax --parties N [--threshold T]\n"
    "                           --count K [--length L] [--seed S] [--ell BITS] [--kappa K]\n"
    "                           [--randomness auto|prss|interactive] [--prime P] --json\n"
    "       privauction-sim auction --input FILE|- [--algorithm bertsekas|paper] [--helpers H]\n"
    "                           [--epsilon E] [--theta T] [--reverse-after T|auto]\n"
    "                           [--start-sweeps K|auto] [--mean-start on|off]\n"
    "                           [--match exact|schwartz-zippel] [--k K]\n"
    "                           [--sz-entries small|full] [--max-iterations M]\n"
    "                           [--fixed-iterations R] [--seed S] [--ell BITS]\n"
    "                           [--randomness auto|prss|interactive] [--check-reference]\n"
    "                           [--transport memory|tls] [--delay-ms D] [--jitter-ms J] --json\n"
    "       privauction-sim party --fleet-dir DIR --id ID --listen-port P --peers ID=PORT,...\n"
    "                           [--receive-timeout-ms T] (auction options) --json\n"
    "             one party of a TLS fleet in this process (for multi-process tests)\n"
    "       privauction-sim pki --dir DIR --ids ID,...   throwaway fleet certificates\n";

// Thrown only inside argument parsing and caught in main: a one-line usage error.
struct UsageError {
  std::string message;
};

class Args {
 public:
  Args(const std::vector<std::string>& a, const std::vector<std::string>& flags) {
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string& k = a[i];
      if (k.rfind("--", 0) != 0) throw UsageError{"unexpected argument '" + k + "'"};
      if (std::find(flags.begin(), flags.end(), k) != flags.end()) {
        values_[k] = "";
        continue;
      }
      if (i + 1 >= a.size()) throw UsageError{"option " + k + " needs a value"};
      values_[k] = a[++i];
    }
  }
  bool Has(const std::string& k) const { return values_.count(k) > 0; }
  std::string Str(const std::string& k, const std::string& def = "") {
    used_.push_back(k);
    return Has(k) ? values_.at(k) : def;
  }
  uint64_t U64(const std::string& k, uint64_t def, uint64_t max) {
    used_.push_back(k);
    if (!Has(k)) return def;
    const std::string& v = values_.at(k);
    bool digits = !v.empty() && v.size() <= 19;
    for (char c : v) digits = digits && c >= '0' && c <= '9';
    if (!digits) throw UsageError{k + " needs a non-negative integer, got '" + v + "'"};
    const uint64_t n = std::stoull(v);
    if (n > max) throw UsageError{k + " must be at most " + std::to_string(max)};
    return n;
  }
  double Double(const std::string& k, double def, double min, double max) {
    used_.push_back(k);
    if (!Has(k)) return def;
    const std::string& v = values_.at(k);
    size_t pos = 0;
    double d = 0;
    try {
      d = std::stod(v, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    if (pos == 0 || pos != v.size() || !(d >= min && d <= max)) {
      throw UsageError{k + " needs a number from " + std::to_string(static_cast<int64_t>(min)) +
                       " to " + std::to_string(static_cast<int64_t>(max)) + ", got '" + v + "'"};
    }
    return d;
  }
  void Require(const std::string& k) {
    if (!Has(k)) throw UsageError{k + " is required"};
  }
  void CheckAllUsed() const {
    for (const auto& [k, v] : values_) {
      if (std::find(used_.begin(), used_.end(), k) == used_.end()) {
        throw UsageError{"unknown option '" + k + "'"};
      }
    }
  }

 private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> used_;
};

RandomnessMode ParseRandomness(const std::string& v) {
  if (v == "auto") return RandomnessMode::kAuto;
  if (v == "prss") return RandomnessMode::kPrss;
  if (v == "interactive") return RandomnessMode::kInteractive;
  throw UsageError{"--randomness must be auto, prss or interactive"};
}

int Report(const privauction::Result<nlohmann::json>& r, const char* ok_field) {
  if (!r.ok()) {
    std::fprintf(stderr, "privauction-sim: %s\n", r.status().message().c_str());
    return r.status().code() == StatusCode::kInvalidArgument ? 2 : 1;
  }
  std::cout << r->dump() << "\n";
  if (ok_field == nullptr) return 0;
  const auto& v = (*r)[ok_field];
  if (v.is_boolean()) return v.get<bool>() ? 0 : 1;
  return v.get<uint64_t>() == 0 ? 0 : 1;
}

int Ops(Args& a) {
  privauction::sim::OpsOptions o;
  a.Require("--op");
  a.Require("--parties");
  a.Require("--count");
  if (!a.Has("--json")) throw UsageError{"--json is required (the only output format)"};
  a.Str("--json");
  o.op = a.Str("--op");
  o.parties = static_cast<int>(a.U64("--parties", 3, 1000));
  o.threshold = a.Has("--threshold") ? static_cast<int>(a.U64("--threshold", 0, 1000)) : -1;
  o.count = a.U64("--count", 1, 100'000'000);
  o.length = a.U64("--length", 10, 1'000'000);
  o.seed = a.U64("--seed", 1, ~uint64_t{0} >> 1);
  o.ell = static_cast<int>(a.U64("--ell", 32, 1000));
  o.kappa = static_cast<int>(a.U64("--kappa", 40, 1000));
  o.randomness = ParseRandomness(a.Str("--randomness", "auto"));
  o.prime = a.Str("--prime");
  a.CheckAllUsed();
  return Report(privauction::sim::RunOps(o), "mismatches");
}

// The options `auction` and `party` share; marks them used, checks all options last.
privauction::sim::AuctionRunOptions ParseAuctionOptions(Args& a) {
  privauction::sim::AuctionRunOptions o;
  a.Require("--input");
  if (!a.Has("--json")) throw UsageError{"--json is required (the only output format)"};
  a.Str("--json");
  const std::string input = a.Str("--input");
  std::string text;
  if (input == "-") {
    std::stringstream ss;
    ss << std::cin.rdbuf();
    text = ss.str();
  } else {
    std::ifstream in(input);
    if (!in) throw UsageError{"cannot read input file '" + input + "'"};
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  const std::string alg = a.Str("--algorithm", "bertsekas");
  if (alg == "bertsekas") o.params.algorithm = privauction::AuctionAlgorithm::kBertsekas;
  else if (alg == "paper") o.params.algorithm = privauction::AuctionAlgorithm::kPaper;
  else throw UsageError{"--algorithm must be bertsekas or paper"};
  o.helpers = static_cast<int>(a.U64("--helpers", 0, 32));
  if (a.Has("--epsilon")) {
    const int64_t e = static_cast<int64_t>(a.U64("--epsilon", 1, int64_t{1} << 62));
    if (e < 1) throw UsageError{"--epsilon must be >= 1"};
    if (o.params.algorithm == privauction::AuctionAlgorithm::kBertsekas) o.epsilon_start = e;
    else o.params.epsilon = e;
  }
  if (a.Has("--theta")) {
    o.theta = static_cast<int64_t>(a.U64("--theta", 6, 1 << 20));
    if (o.theta < 2) throw UsageError{"--theta must be >= 2"};
  }
  // "auto" (the default) lets the auction pick by the shape (privauction::ResolveTuning).
  auto auto_or_int = [&a](const std::string& flag, int max) {
    if (a.Has(flag) && a.Str(flag) == "auto") return privauction::BertsekasTuning::kAuto;
    return a.Has(flag) ? static_cast<int>(a.U64(flag, 0, static_cast<uint64_t>(max)))
                       : privauction::BertsekasTuning::kAuto;
  };
  o.params.bertsekas.reverse_after = auto_or_int("--reverse-after", 64);
  o.params.bertsekas.start_sweeps = auto_or_int("--start-sweeps", 8);
  const std::string mean_start = a.Str("--mean-start", "on");
  if (mean_start != "on" && mean_start != "off") throw UsageError{"--mean-start must be on or off"};
  o.params.bertsekas.mean_start = mean_start == "on";
  const std::string match = a.Str("--match", "exact");
  if (match == "exact") o.params.match = privauction::MatchTest::kExact;
  else if (match == "schwartz-zippel") o.params.match = privauction::MatchTest::kSchwartzZippel;
  else throw UsageError{"--match must be exact or schwartz-zippel"};
  o.params.sz_trials = static_cast<int>(a.U64("--k", 1, 64));
  if (o.params.sz_trials < 1) throw UsageError{"--k must be >= 1"};
  const std::string entries = a.Str("--sz-entries", "small");
  if (entries != "small" && entries != "full") throw UsageError{"--sz-entries must be small or full"};
  o.params.sz_full_field = entries == "full";
  o.params.max_iterations = static_cast<int>(a.U64("--max-iterations", 10000, 10'000'000));
  if (o.params.max_iterations < 1) throw UsageError{"--max-iterations must be >= 1"};
  o.params.fixed_iterations = static_cast<int>(a.U64("--fixed-iterations", 0, 10'000'000));
  o.seed = a.U64("--seed", 1, ~uint64_t{0} >> 1);
  if (a.Has("--ell")) o.ell = static_cast<int>(a.U64("--ell", 32, 62));
  o.randomness = ParseRandomness(a.Str("--randomness", "auto"));
  o.check_reference = o.params.algorithm == privauction::AuctionAlgorithm::kBertsekas ||
                      a.Has("--check-reference");
  a.Str("--check-reference");
  o.transport = a.Str("--transport", "memory");
  if (o.transport != "memory" && o.transport != "tls") {
    throw UsageError{"--transport must be memory or tls"};
  }
  o.delay_ms = a.Double("--delay-ms", 0, 0, 10000);
  o.jitter_ms = a.Double("--jitter-ms", 0, 0, 10000);
  if ((o.delay_ms > 0 || o.jitter_ms > 0) && o.transport != "tls") {
    throw UsageError{"--delay-ms and --jitter-ms need --transport tls"};
  }
  a.CheckAllUsed();
  auto values = privauction::sim::ParseAuctionInput(text);
  if (!values.ok()) throw UsageError{values.status().message()};
  o.values = std::move(values).value();
  return o;
}

int Auction(Args& a) {
  const privauction::sim::AuctionRunOptions o = ParseAuctionOptions(a);
  return Report(privauction::sim::RunAuctionSim(o),
                o.check_reference ? "reference_match" : nullptr);
}

std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t c = s.find(',', start);
    out.push_back(s.substr(start, c == std::string::npos ? std::string::npos : c - start));
    if (c == std::string::npos) break;
    start = c + 1;
  }
  return out;
}

uint16_t ParsePort(const std::string& what, const std::string& v) {
  const bool digits = !v.empty() && v.size() <= 5 && v.find_first_not_of("0123456789") == std::string::npos;
  if (!digits || std::stoul(v) < 1 || std::stoul(v) > 65535) {
    throw UsageError{what + " needs a port 1..65535, got '" + v + "'"};
  }
  return static_cast<uint16_t>(std::stoul(v));
}

int Pki(Args& a) {
  a.Require("--dir");
  a.Require("--ids");
  const std::string dir = a.Str("--dir");
  const std::vector<std::string> ids = SplitCommas(a.Str("--ids"));
  a.CheckAllUsed();
  const Status s = privauction::sim::WriteTestFleet(dir, ids);
  if (!s.ok()) {
    std::fprintf(stderr, "privauction-sim: %s\n", s.message().c_str());
    return 2;
  }
  return 0;
}

int Party(Args& a) {
  privauction::sim::PartyRunOptions p;
  a.Require("--fleet-dir");
  a.Require("--id");
  a.Require("--listen-port");
  a.Require("--peers");
  p.fleet_dir = a.Str("--fleet-dir");
  p.id = a.Str("--id");
  p.listen_port = ParsePort("--listen-port", a.Str("--listen-port"));
  for (const std::string& entry : SplitCommas(a.Str("--peers"))) {
    const size_t eq = entry.find('=');
    if (eq == std::string::npos) throw UsageError{"--peers entries are ID=PORT, got '" + entry + "'"};
    p.peers.push_back({entry.substr(0, eq), "127.0.0.1", ParsePort("--peers", entry.substr(eq + 1))});
  }
  p.receive_timeout_ms = static_cast<int>(a.U64("--receive-timeout-ms", 5000, 600000));
  p.auction = ParseAuctionOptions(a);
  auto r = privauction::sim::RunParty(p);
  if (!r.ok()) {
    std::fprintf(stderr, "privauction-sim: %s\n", r.status().message().c_str());
    return 2;
  }
  std::printf("%s\n", r->dump().c_str());
  return (*r)["status"] == "ok" ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  // Protocol rounds allocate and free multi-megabyte share vectors; keep them on the heap
  // instead of mapping fresh (page-faulting) memory every round.
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::fprintf(stderr, "privauction-sim: missing command (see privauction-sim --help)\n");
    return 2;
  }
  if (args[0] == "--help" || args[0] == "-h") {
    std::fputs(kHelp, stdout);
    return 0;
  }
  try {
    std::vector<std::string> rest(args.begin() + 1, args.end());
    if (args[0] == "ops") {
      Args a(rest, {"--json"});
      return Ops(a);
    }
    if (args[0] == "auction") {
      Args a(rest, {"--json", "--check-reference"});
      return Auction(a);
    }
    if (args[0] == "party") {
      Args a(rest, {"--json", "--check-reference"});
      return Party(a);
    }
    if (args[0] == "pki") {
      Args a(rest, {});
      return Pki(a);
    }
    throw UsageError{"unknown command '" + args[0] + "'"};
  } catch (const UsageError& u) {
    std::fprintf(stderr, "privauction-sim: %s (see privauction-sim --help)\n", u.message.c_str());
    return 2;
  }
}
