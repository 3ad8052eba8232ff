// privauction-sim: runs MPC operations and whole auctions among N parties in one process over
// the in-memory transport, and prints one JSON object.
//
//   privauction-sim ops --op mul|compare|equal|argmax --parties N [--threshold T] --count K
//                       [--length L] [--seed S] [--ell BITS] [--kappa K]
//                       [--randomness auto|prss|interactive] [--prf aes|chacha20] [--prime P]
//                       --json
//   privauction-sim auction --input FILE|- [--algorithm bertsekas|paper] [--helpers H]
//                       [--epsilon E] [--theta T] [--reverse-after T|auto] [--start-sweeps K|auto]
//                       [--mean-start on|off] [--match exact|schwartz-zippel] [--k K]
//                       [--sz-entries small|full] [--max-iterations M] [--fixed-iterations R]
//                       [--seed S] [--ell BITS|derived] [--ell-ceiling C]
//                       [--randomness ...] [--prf aes|chacha20] [--check-reference]
//                       [--link-rtt-ms R] [--link-mbit B]
//                       [--relay auto|all-to-all|king] [--argmax auto|all-pairs|tournament]
//                       [--squares auto|reduced|direct] [--committee C | --committee-ids I,...]
//                       [--security semi-honest|malicious]
//                       [--test-cheat-party P --test-cheat-at input|mul|reshare|king|open|bits|output
//                        [--test-cheat-occurrence K] [--test-cheat-delta D]
//                        [--test-cheat-element E] [--test-cheat-victim V]]   (test hook)
//                       --json
//                       (the JSON's modelled_s and bytes_total: doc/protocols.md, "Traffic")
//
//   privauction-sim party --fleet-dir DIR --id ID --listen-port P --peers ID=PORT,... (auction
//                       options) --json     one party of a TLS fleet (multi-process tests)
//   privauction-sim pki --dir DIR --ids ID,...   throwaway fleet certificates
//
// Options are parsed with CLI11: `privauction-sim --help` and `privauction-sim CMD --help`
// list them with their ranges. Exit codes: 0 success, 1 the run failed (or reported
// mismatches), 2 bad arguments or input, with a one-line reason on stderr.
#include <malloc.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sim_auction.h"
#include "sim_party.h"
#include "sim_ops.h"

namespace {

using privauction::RandomnessMode;
using privauction::Status;
using privauction::StatusCode;

// Thrown only while turning parsed options into run options and caught in main: a one-line
// usage error (exit 2), like CLI11's own parse errors.
struct UsageError {
  std::string message;
};

RandomnessMode ParseRandomness(const std::string& v) {
  if (v == "prss") return RandomnessMode::kPrss;
  if (v == "interactive") return RandomnessMode::kInteractive;
  return RandomnessMode::kAuto;  // CLI11 has checked it is one of the three
}

const std::vector<std::string> kRandomness = {"auto", "prss", "interactive"};
const std::vector<std::string> kPrf = {"aes", "chacha20"};

privauction::PrfKind ParsePrf(const std::string& v) {
  return privauction::PrfKindFromName(v).value_or(privauction::PrfKind::kAes128);  // checked
}

// "auto" or an integer in [0, max].
CLI::Validator AutoOrRange(int max) {
  return CLI::Validator(
      [max](std::string& v) -> std::string {
        if (v == "auto") return "";
        const bool digits = !v.empty() && v.size() <= 9 &&
                            v.find_first_not_of("0123456789") == std::string::npos;
        if (digits && std::stoi(v) <= max) return "";
        return "must be auto or an integer from 0 to " + std::to_string(max) + ", got '" + v + "'";
      },
      "auto|0.." + std::to_string(max));
}

// A number in [min, max] (CLI::Range would print the bounds with six decimals).
CLI::Validator NumberRange(double min, double max) {
  return CLI::Validator(
      [min, max](std::string& v) -> std::string {
        size_t pos = 0;
        double d = 0;
        try {
          d = std::stod(v, &pos);
        } catch (const std::exception&) {
          pos = 0;
        }
        if (pos != 0 && pos == v.size() && d >= min && d <= max) return "";
        return "needs a number from " + std::to_string(static_cast<int64_t>(min)) + " to " +
               std::to_string(static_cast<int64_t>(max)) + ", got '" + v + "'";
      },
      "NUMBER in [" + std::to_string(static_cast<int64_t>(min)) + ", " +
          std::to_string(static_cast<int64_t>(max)) + "]");
}

// The options `auction` and `party` share, as parsed; turned into run options after parsing.
struct AuctionArgs {
  std::string input, algorithm = "bertsekas", reverse_after = "auto", start_sweeps = "auto";
  std::string rectangular = "auto";
  std::string mean_start = "on", match = "exact", sz_entries = "small", randomness = "auto";
  std::string transport = "memory", relay = "auto", argmax = "auto", squares = "auto";
  std::string prf = "aes", security = "semi-honest";
  // Test hook: one party cheats (privauction_sim's --test-cheat-*).
  int test_cheat_party = -1;
  std::string test_cheat_at = "mul";
  uint64_t test_cheat_occurrence = 0, test_cheat_delta = 1, test_cheat_element = 0;
  int test_cheat_victim = -1;
  int helpers = 0, k = 1, max_iterations = 10000, fixed_iterations = 0, ell_ceiling = 16;
  std::string ell;  // BITS or "derived"
  int64_t epsilon = 1, theta = 6;
  uint64_t seed = 1;
  double delay_ms = 0, jitter_ms = 0;
  double link_rtt_ms = privauction::LinkModel{}.rtt_ms, link_mbit = privauction::LinkModel{}.mbit;
  bool check_reference = false, json = false;
  bool plan_only = false;          // auction only: print the plan, run nothing
  int committee = 0;               // auction only: the first C parties compute
  std::vector<int> committee_ids;  // auction only: these parties compute
  CLI::Option* epsilon_opt = nullptr;
  CLI::Option* theta_opt = nullptr;
  CLI::Option* ell_opt = nullptr;
};

void AddAuctionOptions(CLI::App* app, AuctionArgs* a) {
  app->add_option("--input", a->input, "JSON {\"values\": [[...], ...]}, or - for stdin")
      ->required();
  app->add_option("--algorithm", a->algorithm)->check(CLI::IsMember({"bertsekas", "paper"}));
  app->add_option("--helpers", a->helpers, "compute-only parties")->check(CLI::Range(0, 32));
  a->epsilon_opt = app->add_option("--epsilon", a->epsilon,
                                   "bertsekas: first epsilon (scaled); paper: the increment")
                       ->check(CLI::Range(int64_t{1}, int64_t{1} << 62));
  a->theta_opt = app->add_option("--theta", a->theta, "bertsekas: epsilon-scaling divisor")
                     ->check(CLI::Range(int64_t{2}, int64_t{1} << 20));
  app->add_option("--reverse-after", a->reverse_after)->check(AutoOrRange(64));
  app->add_option("--start-sweeps", a->start_sweeps)->check(AutoOrRange(8));
  app->add_option("--rectangular", a->rectangular,
                  "bertsekas, n != m: auto/on (the smaller side bids, no padding) or off (pad to "
                  "square)")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  app->add_option("--mean-start", a->mean_start)->check(CLI::IsMember({"on", "off"}));
  app->add_option("--match", a->match)->check(CLI::IsMember({"exact", "schwartz-zippel"}));
  app->add_option("--k", a->k, "Schwartz-Zippel trials")->check(CLI::Range(1, 64));
  app->add_option("--sz-entries", a->sz_entries)->check(CLI::IsMember({"small", "full"}));
  app->add_option("--max-iterations", a->max_iterations)->check(CLI::Range(1, 10'000'000));
  app->add_option("--fixed-iterations", a->fixed_iterations)->check(CLI::Range(0, 10'000'000));
  app->add_option("--seed", a->seed)->check(CLI::Range(uint64_t{0}, ~uint64_t{0} >> 1));
  a->ell_opt = app->add_option("--ell", a->ell,
                               "value bits 2..62, or derived: computed on shares below "
                               "--ell-ceiling, as a daemon does (default: what the values need)")
                   ->check(CLI::Range(2, 62) | CLI::IsMember({"derived"}));
  app->add_option("--ell-ceiling", a->ell_ceiling, "with --ell derived: the ceiling (default 16)")
      ->check(CLI::Range(2, 62));
  app->add_option("--randomness", a->randomness)->check(CLI::IsMember(kRandomness));
  app->add_option("--prf", a->prf, "the PRF and DRBG cipher: aes (AES-128) or chacha20")
      ->check(CLI::IsMember(kPrf));
  app->add_flag("--check-reference", a->check_reference,
                "paper: compare with the plaintext reference (bertsekas always does)");
  app->add_option("--transport", a->transport)->check(CLI::IsMember({"memory", "tls"}));
  app->add_option("--delay-ms", a->delay_ms, "tls: one-way delay per link")
      ->check(NumberRange(0, 10000));
  app->add_option("--jitter-ms", a->jitter_ms, "tls: extra uniform delay per chunk")
      ->check(NumberRange(0, 10000));
  app->add_option("--link-rtt-ms", a->link_rtt_ms,
                  "link model: round-trip time, for modelled_s (default 4: Wi-Fi)")
      ->check(NumberRange(0, 10000));
  app->add_option("--link-mbit", a->link_mbit,
                  "link model: the channel all parties share, Mbit/s, for modelled_s "
                  "(default 50: Wi-Fi)")
      ->check(NumberRange(0, 1e6));
  app->add_option("--relay", a->relay, "bertsekas: auto (the cost model), all-to-all or king")
      ->check(CLI::IsMember({"auto", "all-to-all", "king"}));
  app->add_option("--argmax", a->argmax, "bertsekas: auto, all-pairs or tournament")
      ->check(CLI::IsMember({"auto", "all-pairs", "tournament"}));
  app->add_option("--squares", a->squares,
                  "bertsekas: auto, reduced or direct")
      ->check(CLI::IsMember({"auto", "reduced", "direct"}));
  app->add_option("--security", a->security,
                  "semi-honest (default) or malicious: security with abort against t < N/2 "
                  "cheating parties (in-memory transport)")
      ->check(CLI::IsMember({"semi-honest", "malicious"}));
  app->add_option("--test-cheat-party", a->test_cheat_party,
                  "test hook: this party cheats once (in-memory transport); the report says "
                  "what the honest parties got")
      ->check(NumberRange(0, 300));
  app->add_option("--test-cheat-at", a->test_cheat_at,
                  "test hook: the phase: input, mul, reshare, king, open, bits, match or output")
      ->check(CLI::IsMember({"input", "mul", "reshare", "king", "open", "bits", "match",
                             "output"}));
  app->add_option("--test-cheat-occurrence", a->test_cheat_occurrence,
                  "test hook: the cheat's round among that phase's rounds (from 0)");
  app->add_option("--test-cheat-delta", a->test_cheat_delta, "test hook: the error added")
      ->check(NumberRange(uint64_t{1}, ~uint64_t{0}));
  app->add_option("--test-cheat-element", a->test_cheat_element,
                  "test hook: which element of the round (mod its count)");
  app->add_option("--test-cheat-victim", a->test_cheat_victim,
                  "test hook: the one receiver of the error (-1: all, and a consistent product "
                  "error)")
      ->check(NumberRange(-1, 300));
  app->add_flag("--json", a->json, "print one JSON object (the only output format)")->required();
}

std::string ReadInput(const std::string& input) {
  std::stringstream ss;
  if (input == "-") {
    ss << std::cin.rdbuf();
  } else {
    std::ifstream in(input);
    if (!in) throw UsageError{"cannot read input file '" + input + "'"};
    ss << in.rdbuf();
  }
  return ss.str();
}

// Committee mode (auction only): the robots outside the committee are input/output clients.
void AddCommitteeOptions(CLI::App* app, AuctionArgs* a) {
  auto* c = app->add_option("--committee", a->committee,
                            "committee mode: the first C parties (robots, then helpers) compute "
                            "and the other robots only deal their rows and receive their tasks")
                ->check(CLI::Range(3, 288));
  app->add_option("--committee-ids", a->committee_ids,
                  "committee mode: these party indices (0-based, robots first) compute")
      ->delimiter(',')
      ->excludes(c);
  app->add_flag("--plan-only", a->plan_only,
                "check the input and print the chosen variants and the exact per-iteration "
                "cost (variants.estimate_per_iteration) without running the auction");
}

privauction::sim::AuctionRunOptions ToAuctionOptions(const AuctionArgs& a) {
  privauction::sim::AuctionRunOptions o;
  for (int k = 0; k < a.committee; ++k) o.committee.push_back(k);
  o.committee.insert(o.committee.end(), a.committee_ids.begin(), a.committee_ids.end());
  std::sort(o.committee.begin(), o.committee.end());
  const std::string text = ReadInput(a.input);
  const bool bertsekas = a.algorithm == "bertsekas";
  o.params.algorithm = bertsekas ? privauction::AuctionAlgorithm::kBertsekas
                                 : privauction::AuctionAlgorithm::kPaper;
  o.helpers = a.helpers;
  if (a.epsilon_opt->count() > 0) {
    if (bertsekas) o.epsilon_start = a.epsilon;
    else o.params.epsilon = a.epsilon;
  }
  if (a.theta_opt->count() > 0) o.theta = a.theta;
  // "auto" (the default) lets the auction pick by the shape (privauction::ResolveTuning).
  auto auto_or_int = [](const std::string& v) {
    return v == "auto" ? privauction::BertsekasTuning::kAuto : std::stoi(v);
  };
  o.params.bertsekas.reverse_after = auto_or_int(a.reverse_after);
  o.params.bertsekas.start_sweeps = auto_or_int(a.start_sweeps);
  o.params.bertsekas.rectangular = a.rectangular == "auto" ? privauction::BertsekasTuning::kAuto
                                   : a.rectangular == "on"  ? 1
                                                            : 0;
  o.params.bertsekas.mean_start = a.mean_start == "on";
  o.params.match = a.match == "exact" ? privauction::MatchTest::kExact
                                      : privauction::MatchTest::kSchwartzZippel;
  o.params.sz_trials = a.k;
  o.params.sz_full_field = a.sz_entries == "full";
  o.params.max_iterations = a.max_iterations;
  o.params.fixed_iterations = a.fixed_iterations;
  o.seed = a.seed;
  if (a.ell == "derived") {
    o.derive_ell = true;
    o.ell_ceiling = a.ell_ceiling;
  } else if (a.ell_opt->count() > 0) {
    o.ell = std::stoi(a.ell);  // checked by CLI11: 2..62
  }
  o.randomness = ParseRandomness(a.randomness);
  o.prf = ParsePrf(a.prf);
  o.check_reference = bertsekas || a.check_reference;
  o.plan_only = a.plan_only;
  o.transport = a.transport;
  o.delay_ms = a.delay_ms;
  o.jitter_ms = a.jitter_ms;
  if ((o.delay_ms > 0 || o.jitter_ms > 0) && o.transport != "tls") {
    throw UsageError{"--delay-ms and --jitter-ms need --transport tls"};
  }
  o.relay = a.relay;
  o.argmax = a.argmax;
  o.squares = a.squares;
  o.security = a.security == "malicious" ? privauction::Security::kMalicious
                                         : privauction::Security::kSemiHonest;
  o.test_cheat_party = a.test_cheat_party;
  if (a.test_cheat_party >= 0) {
    o.test_cheat.phase = *privauction::CheatPhaseFromName(a.test_cheat_at);
    o.test_cheat.occurrence = a.test_cheat_occurrence;
    o.test_cheat.delta = a.test_cheat_delta;
    o.test_cheat.element = a.test_cheat_element;
    o.test_cheat.victim = a.test_cheat_victim;
    if (o.transport != "memory") throw UsageError{"--test-cheat-party needs the in-memory transport"};
  }
  if (o.security == privauction::Security::kMalicious && o.transport != "memory") {
    throw UsageError{"--security malicious runs on the in-memory transport only (this revision)"};
  }
  o.link = privauction::LinkModel{a.link_rtt_ms, a.link_mbit};
  if (const Status s = privauction::CheckLinkModel(o.link); !s.ok()) {
    throw UsageError{"--link-rtt-ms/--link-mbit: " + s.message()};
  }
  auto values = privauction::sim::ParseAuctionInput(text);
  if (!values.ok()) throw UsageError{values.status().message()};
  o.values = std::move(values).value();
  return o;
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

struct OpsArgs {
  privauction::sim::OpsOptions o;
  std::string randomness = "auto", prf = "aes";
  bool json = false;
  CLI::Option* threshold_opt = nullptr;
};

void AddOpsOptions(CLI::App* app, OpsArgs* a) {
  app->add_option("--op", a->o.op, "mul, compare, equal, argmax or argmax-pairwise")->required();
  app->add_option("--parties", a->o.parties)->required()->check(CLI::Range(0, 1000));
  a->threshold_opt = app->add_option("--threshold", a->o.threshold, "default: floor((N - 1) / 2)")
                         ->check(CLI::Range(0, 1000));
  app->add_option("--count", a->o.count)->required()->check(CLI::Range(size_t{0}, size_t{100'000'000}));
  app->add_option("--length", a->o.length, "argmax vector length")
      ->check(CLI::Range(size_t{0}, size_t{1'000'000}));
  app->add_option("--seed", a->o.seed)->check(CLI::Range(uint64_t{0}, ~uint64_t{0} >> 1));
  app->add_option("--ell", a->o.ell)->check(CLI::Range(0, 1000));
  app->add_option("--kappa", a->o.kappa)->check(CLI::Range(0, 1000));
  app->add_option("--randomness", a->randomness)->check(CLI::IsMember(kRandomness));
  app->add_option("--prf", a->prf, "the PRF and DRBG cipher: aes (AES-128) or chacha20")
      ->check(CLI::IsMember(kPrf));
  app->add_option("--prime", a->o.prime, "the field's prime (default 2^127 - 1)");
  app->add_flag("--json", a->json, "print one JSON object (the only output format)")->required();
}

struct PartyArgs {
  privauction::sim::PartyRunOptions p;
  int listen_port = 0;
  std::string peers;
};

void AddPartyOptions(CLI::App* app, PartyArgs* a) {
  app->add_option("--fleet-dir", a->p.fleet_dir, "certificates written by `pki`")->required();
  app->add_option("--id", a->p.id, "this party's peer id")->required();
  app->add_option("--listen-port", a->listen_port)->required()->check(CLI::Range(1, 65535));
  app->add_option("--peers", a->peers, "every other party, ID=PORT,... on 127.0.0.1")->required();
  app->add_option("--receive-timeout-ms", a->p.receive_timeout_ms,
                  "outer ceiling on one wait for a peer (failures are found by the bounds below)")
      ->check(CLI::Range(0, 86400000))
      ->capture_default_str();
  app->add_option("--dead-after-ms", a->p.dead_after_ms,
                  "a link on which nothing arrives for this long is down")
      ->check(CLI::Range(100, 600000))
      ->capture_default_str();
  app->add_option("--heartbeat-ms", a->p.heartbeat_ms, "heartbeat period, less than dead-after")
      ->check(CLI::Range(10, 60000))
      ->capture_default_str();
  app->add_option("--progress-ms", a->p.progress_ms,
                  "a live peer stuck at one step this long is cut off (0: no bound)")
      ->check(CLI::Range(0, 86400000))
      ->capture_default_str();
  app->add_option("--test-stall-at-step", a->p.test_stall_at_step,
                  "test hook: hang from this engine step on, links up, sending nothing")
      ->check(CLI::Range(uint64_t{1}, uint64_t{1} << 40));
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

int RunParty(PartyArgs& a, const AuctionArgs& auction) {
  a.p.listen_port = static_cast<uint16_t>(a.listen_port);
  for (const std::string& entry : SplitCommas(a.peers)) {
    const size_t eq = entry.find('=');
    if (eq == std::string::npos) throw UsageError{"--peers entries are ID=PORT, got '" + entry + "'"};
    a.p.peers.push_back({entry.substr(0, eq), "127.0.0.1", ParsePort("--peers", entry.substr(eq + 1))});
  }
  a.p.auction = ToAuctionOptions(auction);
  if (a.p.auction.security == privauction::Security::kMalicious ||
      a.p.auction.test_cheat_party >= 0) {
    throw UsageError{"party: --security malicious and --test-cheat-* are for the in-memory "
                     "auction only (this revision)"};
  }
  auto r = privauction::sim::RunParty(a.p);
  if (!r.ok()) {
    std::fprintf(stderr, "privauction-sim: %s\n", r.status().message().c_str());
    return 2;
  }
  std::printf("%s\n", r->dump().c_str());
  return (*r)["status"] == "ok" ? 0 : 1;
}

int RunPki(const std::string& dir, const std::string& ids) {
  const Status s = privauction::sim::WriteTestFleet(dir, SplitCommas(ids));
  if (!s.ok()) {
    std::fprintf(stderr, "privauction-sim: %s\n", s.message().c_str());
    return 2;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Protocol rounds allocate and free multi-megabyte share vectors; keep them on the heap
  // instead of mapping fresh (page-faulting) memory every round.
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  CLI::App app{"privauction-sim: MPC operations and whole auctions among N parties in one "
               "process (in memory or over TLS on loopback); prints one JSON object. Exit codes: "
               "0 success, 1 the run failed (or reported mismatches), 2 bad arguments or input."};
  app.require_subcommand(1);
  OpsArgs ops;
  AddOpsOptions(app.add_subcommand("ops", "run one MPC operation many times and check it"), &ops);
  AuctionArgs auction;
  CLI::App* auction_cmd = app.add_subcommand("auction", "run a whole auction");
  AddAuctionOptions(auction_cmd, &auction);
  AddCommitteeOptions(auction_cmd, &auction);
  CLI::App* party_cmd = app.add_subcommand(
      "party", "one party of a TLS fleet in this process (for multi-process tests)");
  PartyArgs party;
  AuctionArgs party_auction;
  AddPartyOptions(party_cmd, &party);
  AddAuctionOptions(party_cmd, &party_auction);
  CLI::App* pki_cmd = app.add_subcommand("pki", "write throwaway fleet certificates");
  std::string pki_dir, pki_ids;
  pki_cmd->add_option("--dir", pki_dir)->required();
  pki_cmd->add_option("--ids", pki_ids, "peer ids, ID,...")->required();
  // CLI11 would say only "A subcommand is required" for a mistyped command.
  const std::vector<std::string> commands = {"ops", "auction", "party", "pki"};
  if (argc > 1 && argv[1][0] != '-' &&
      std::find(commands.begin(), commands.end(), argv[1]) == commands.end()) {
    std::fprintf(stderr, "privauction-sim: unknown command '%s' (see privauction-sim --help)\n",
                 argv[1]);
    return 2;
  }
  try {
    app.parse(argc, argv);
    if (app.got_subcommand("ops")) {
      if (ops.threshold_opt->count() == 0) ops.o.threshold = -1;
      ops.o.randomness = ParseRandomness(ops.randomness);
      ops.o.prf = ParsePrf(ops.prf);
      return Report(privauction::sim::RunOps(ops.o), "mismatches");
    }
    if (app.got_subcommand("auction")) {
      const privauction::sim::AuctionRunOptions o = ToAuctionOptions(auction);
      if (o.test_cheat_party >= 0) return Report(privauction::sim::RunAuctionSim(o), "no_wrong_task");
      return Report(privauction::sim::RunAuctionSim(o),
                    o.check_reference && !o.plan_only ? "reference_match" : nullptr);
    }
    if (app.got_subcommand("party")) return RunParty(party, party_auction);
    return RunPki(pki_dir, pki_ids);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {  // --help of a subcommand
      return app.exit(e);
    }
    std::fprintf(stderr, "privauction-sim: %s (see privauction-sim --help)\n", e.what());
    return 2;
  } catch (const UsageError& u) {
    std::fprintf(stderr, "privauction-sim: %s (see privauction-sim --help)\n", u.message.c_str());
    return 2;
  }
}
