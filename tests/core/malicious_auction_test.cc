// The auctions in malicious mode (Security::kMalicious), N parties in one process:
// honest runs are optimal (checked against the Hungarian algorithm) at about twice the bytes;
// and over randomised cheats by one party (TestCheat: random party, phase, round, receiver,
// element and error) no honest robot ever receives a wrong task. The same cheats in
// semi-honest mode deliver wrong tasks (the documented contrast). Shapes: square, more tasks
// than robots (the rectangular auction), robots with a helper; variants: all-pairs and
// tournament argmax, reduced and direct squares, both relays (all-to-all and the king); and the
// paper's auction with its exact match test (3 x 3 and 3 x 4, both relays) and with the
// Schwartz-Zippel determinant test (small and full-field entries, one trial and several).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <random>
#include <tuple>

#include "exact_solver.h"
#include "privauction/auction.h"
#include "privauction/committee.h"
#include "privauction/determinant.h"
#include "privauction/local_cluster.h"

namespace privauction {
namespace {

using Values = std::vector<std::vector<int64_t>>;

struct Config {
  int n, m, helpers;
  ArgmaxMethod argmax;
  SquareOpening squares;
  Relay relay;
  Values values;
  AuctionAlgorithm algorithm = AuctionAlgorithm::kBertsekas;
  std::vector<int> committee = {};  // committee mode: the members; the other robots are clients
  MatchTest match = MatchTest::kExact;  // the paper's auction
  SzOptions sz = {};                    // with match = kSchwartzZippel
  // kInteractive: the randomness of fleets past 12 computing peers (no PRSS), forced here.
  RandomnessMode randomness = RandomnessMode::kAuto;
};

struct AuctionRun {
  std::vector<Status> status;              // per party
  std::vector<std::optional<int>> tasks;   // per robot
  EngineStats cheater;                     // the cheating party's engine counters
  EngineStats first;                       // party 0's
  int iterations = 0;                      // endpoint 0's, when it finished
};

AuctionParams ParamsFor(const Config& c) {
  AuctionParams p;
  p.ell = 7;  // values in [0, 40]
  p.max_iterations = 50;  // honest runs need at most about 30; a diverging cheat stops here
  p.variants.argmax = c.argmax;
  p.variants.squares = c.squares;
  p.algorithm = c.algorithm;
  if (c.algorithm == AuctionAlgorithm::kPaper) p.max_iterations = 400;
  p.match = c.match;
  p.sz_trials = c.sz.trials;
  p.sz_full_field = c.sz.full_field_entries;
  return p;
}

// `max_iterations` > 0 caps the run below ParamsFor's 50 (a search that expects most runs to
// diverge stops them sooner).
AuctionRun RunConfig(const Config& c, Security security, int cheat_party = -1, TestCheat cheat = {},
                     int max_iterations = 0) {
  ClusterOptions o;
  o.parties = c.n + c.helpers;
  o.seed = 11;
  o.engine.security = security;
  o.engine.relay = c.relay;
  o.engine.randomness = c.randomness;
  o.engine.receive_timeout = std::chrono::milliseconds(20000);
  o.engine.abort_grace = std::chrono::milliseconds(20);  // every detected cheat ends in an abort
  // Bounded, so that a client that never hears from the members fails the run instead of
  // hanging it (the default is an hour).
  o.client_output_timeout = std::chrono::milliseconds(60000);
  o.test_hooks.cheat_party = cheat_party;
  o.test_hooks.cheat = cheat;
  o.committee = c.committee;
  AuctionParams params = ParamsFor(c);
  if (max_iterations > 0) params.max_iterations = max_iterations;
  AuctionRun run;
  run.tasks.resize(c.n);
  std::mutex mu;
  auto record = [&](int endpoint, const AuctionOutcome& out) {
    std::lock_guard<std::mutex> lock(mu);
    if (endpoint < c.n) run.tasks[endpoint] = out.task;
    if (endpoint == 0) run.iterations = out.iterations;
  };
  auto r = RunLocalCluster(
      Field::Mersenne127(), o,
      [&](PartyContext& ctx) -> Status {
        Engine& e = ctx.engine();
        const int me = e.endpoint(e.self());
        const std::vector<int64_t> row = me < c.n ? c.values[me] : std::vector<int64_t>{};
        PA_ASSIGN_OR_RETURN(AuctionOutcome out, RunAuction(e, AuctionShape{c.n, c.m}, params, row));
        record(me, out);
        return Status::Ok();
      },
      [&](CommitteeClient& client) -> Status {
        PA_ASSIGN_OR_RETURN(AuctionOutcome out,
                            RunAuctionClient(client, AuctionShape{c.n, c.m}, params,
                                             c.values[client.self()]));
        record(client.self(), out);
        return Status::Ok();
      });
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  if (!r.ok()) return run;
  for (const auto& out : *r) run.status.push_back(out.status);
  run.first = (*r)[0].total_stats;
  if (cheat_party >= 0) run.cheater = (*r)[cheat_party].total_stats;
  return run;
}

// The optimum by the Hungarian algorithm, the robots' rows padded with zero rows to square.
int64_t Optimum(const Values& v) {
  const size_t m = v[0].size();
  testing_exact::Matrix a(m, std::vector<int64_t>(m, 0));
  for (size_t i = 0; i < v.size(); ++i) a[i] = v[i];
  std::vector<int> assignment;
  return static_cast<int64_t>(testing_exact::HungarianMax(a, &assignment));
}

int64_t Total(const Values& v, const std::vector<std::optional<int>>& tasks) {
  int64_t total = 0;
  for (size_t i = 0; i < tasks.size(); ++i) {
    if (tasks[i]) total += v[i][*tasks[i]];
  }
  return total;
}

std::vector<Config> Configs() {
  std::mt19937_64 g(2712);
  std::vector<Config> out;
  const std::tuple<int, int, int> shapes[] = {{3, 3, 0}, {3, 5, 0}, {2, 4, 1}, {4, 4, 0}};
  for (const auto& [n, m, h] : shapes) {
    for (ArgmaxMethod argmax : {ArgmaxMethod::kAllPairs, ArgmaxMethod::kTournament}) {
      for (SquareOpening squares : {SquareOpening::kReduced, SquareOpening::kDirect}) {
        Values v(n, std::vector<int64_t>(m));
        for (auto& row : v) {
          for (auto& x : row) x = static_cast<int64_t>(g() % 41);
        }
        for (Relay relay : {Relay::kAllToAll, Relay::kKing}) {
          out.push_back(Config{n, m, h, argmax, squares, relay, v});
        }
      }
    }
  }
  return out;
}

// The paper's auction, square and padded, on both relays: the exact match test, then the
// Schwartz-Zippel test with small entries (3 x 3: one trial; 3 x 4: two, scaled determinants)
// and with full-field entries (one trial, 3 x 3 on the king relay, 3 x 4 all-to-all).
std::vector<Config> PaperConfigs() {
  std::mt19937_64 g(4711);
  std::vector<Config> out;
  const std::pair<int, int> shapes[] = {{3, 3}, {3, 4}};
  for (const auto& [n, m] : shapes) {
    Values v(n, std::vector<int64_t>(m));
    for (auto& row : v) {
      for (auto& x : row) x = static_cast<int64_t>(g() % 41);
    }
    for (Relay relay : {Relay::kAllToAll, Relay::kKing}) {
      out.push_back(Config{n, m, 0, ArgmaxMethod::kAllPairs, SquareOpening::kDirect, relay, v,
                           AuctionAlgorithm::kPaper});
    }
    for (Relay relay : {Relay::kAllToAll, Relay::kKing}) {
      Config c = out.back();
      c.relay = relay;
      c.match = MatchTest::kSchwartzZippel;
      c.sz = SzOptions{m == 3 ? 1 : 2, false};
      out.push_back(c);
    }
    Config full = out.back();
    full.relay = m == 3 ? Relay::kKing : Relay::kAllToAll;
    full.sz = SzOptions{1, true};
    out.push_back(full);
  }
  return out;
}

// Committee mode: 4 robots and a helper, a committee of 3 (two robots and the helper), so
// robots 1 and 3 are clients that deal their rows and receive their tasks; both relays.
std::vector<Config> CommitteeConfigs() {
  std::mt19937_64 g(1234);
  std::vector<Config> out;
  Values v(4, std::vector<int64_t>(4));
  for (auto& row : v) {
    for (auto& x : row) x = static_cast<int64_t>(g() % 41);
  }
  for (Relay relay : {Relay::kAllToAll, Relay::kKing}) {
    out.push_back(Config{4, 4, 1, ArgmaxMethod::kTournament, SquareOpening::kDirect, relay, v,
                         AuctionAlgorithm::kBertsekas, {0, 2, 4}});
  }
  return out;
}

// Interactive randomness (what a fleet of more than 12 computing peers uses): the random
// sharings are dealt, recorded and checked, the check's coin and fresh values ride on the
// coin rounds, and random integers are made from verified bits. Three and four parties (an
// even count: the reduced sharings are checked too), both relays, the paper's auction with
// full-field Schwartz-Zippel entries (IsNonzeroShared's integers) and committee mode.
std::vector<Config> InteractiveConfigs() {
  std::vector<Config> out;
  const std::vector<Config> square = Configs();
  // 3 x 3 all-pairs with reduced squares; 4 x 4 tournament with direct squares; both relays.
  for (size_t k : {size_t{0}, size_t{1}, size_t{30}, size_t{31}}) {
    Config c = square[k];
    c.randomness = RandomnessMode::kInteractive;
    out.push_back(c);
  }
  Config paper = PaperConfigs()[4];  // 3 x 3, full-field entries, the king relay
  paper.randomness = RandomnessMode::kInteractive;
  out.push_back(paper);
  Config committee = CommitteeConfigs()[1];
  committee.randomness = RandomnessMode::kInteractive;
  out.push_back(committee);
  return out;
}

std::vector<Config> AllConfigs() {
  std::vector<Config> all = Configs();
  for (Config& c : PaperConfigs()) all.push_back(std::move(c));
  for (Config& c : CommitteeConfigs()) all.push_back(std::move(c));
  for (Config& c : InteractiveConfigs()) all.push_back(std::move(c));
  return all;
}

TEST(MaliciousAuction, CommitteeModeIsOptimalAndTheClientsRowsAreChecked) {
  for (const Config& c : CommitteeConfigs()) {
    AuctionRun mal = RunConfig(c, Security::kMalicious);
    for (const Status& s : mal.status) ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_EQ(Total(c.values, mal.tasks), Optimum(c.values));
    EXPECT_EQ(mal.tasks, RunConfig(c, Security::kSemiHonest).tasks);
    EXPECT_GT(mal.first.verified_inputs, 0u);
    // Client 1 deals member 2 (endpoint 4, the helper) a share off the polynomial: every member
    // aborts at input dealing, and the clients hear of it.
    TestCheat cheat;
    cheat.phase = CheatPhase::kInput;
    cheat.victim = 2;
    cheat.delta = 77;
    AuctionRun bad = RunConfig(c, Security::kMalicious, 1, cheat);
    for (int i : {0, 2, 3, 4}) {
      ASSERT_FALSE(bad.status[i].ok()) << i;
      ASSERT_TRUE(bad.status[i].abort_info().has_value()) << bad.status[i].ToString();
      EXPECT_EQ(bad.status[i].abort_info()->cause, StatusCode::kIntegrity)
          << bad.status[i].ToString();
    }
    EXPECT_NE(bad.status[0].message().find("input dealing"), std::string::npos)
        << bad.status[0].message();
    // Member 0 sends client 3 a wrong output share: the client finds its shares off one
    // polynomial and reports the integrity failure; it gets no task.
    TestCheat out;
    out.phase = CheatPhase::kOutput;
    out.victim = 3;
    out.delta = 5;
    AuctionRun lie = RunConfig(c, Security::kMalicious, 0, out);
    ASSERT_FALSE(lie.status[3].ok());
    EXPECT_EQ(lie.status[3].abort_info()->cause, StatusCode::kIntegrity) << lie.status[3].ToString();
    EXPECT_FALSE(lie.tasks[3].has_value());
  }
}

// The paper's auction is epsilon-optimal (within n epsilon of the optimum, epsilon = 1), with
// random tie-breaking noise, so malicious and semi-honest runs may pick different optimal tasks.
TEST(MaliciousAuction, ThePaperAuctionRunsVerifiedWithEitherMatchTest) {
  for (const Config& c : PaperConfigs()) {
    AuctionRun mal = RunConfig(c, Security::kMalicious);
    AuctionRun semi = RunConfig(c, Security::kSemiHonest);
    for (const Status& s : mal.status) ASSERT_TRUE(s.ok()) << s.ToString();
    for (const Status& s : semi.status) ASSERT_TRUE(s.ok()) << s.ToString();
    std::printf("paper %dx%d %s %s: %d/%d iterations, malicious/semi-honest bytes %.2f, rounds "
                "%.2f (whole runs)\n",
                c.n, c.m,
                c.match == MatchTest::kExact ? "exact"
                : c.sz.full_field_entries    ? "schwartz-zippel full-field"
                                             : "schwartz-zippel small",
                c.relay == Relay::kKing ? "king" : "all-to-all", mal.iterations, semi.iterations,
                static_cast<double>(mal.first.bytes_sent) / semi.first.bytes_sent,
                static_cast<double>(mal.first.rounds) / semi.first.rounds);
    std::vector<bool> taken(c.m, false);
    for (const auto& t : mal.tasks) {
      ASSERT_TRUE(t.has_value());
      ASSERT_FALSE(taken[*t]) << "two robots got task " << *t;
      taken[*t] = true;
    }
    EXPECT_GE(Total(c.values, mal.tasks), Optimum(c.values) - c.n) << c.n << "x" << c.m;
    EXPECT_GT(mal.first.verifications, 0u);
  }
}

TEST(MaliciousAuction, HonestRunsAreOptimalAtAboutTwiceTheBytes) {
  for (const Config& c : Configs()) {
    AuctionRun mal = RunConfig(c, Security::kMalicious);
    AuctionRun semi = RunConfig(c, Security::kSemiHonest);
    for (const Status& s : mal.status) ASSERT_TRUE(s.ok()) << s.ToString();
    for (const Status& s : semi.status) ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_EQ(Total(c.values, mal.tasks), Optimum(c.values)) << c.n << "x" << c.m;
    EXPECT_EQ(mal.tasks, semi.tasks);
    EXPECT_GT(mal.first.verifications, 0u);
    const double bytes = static_cast<double>(mal.first.bytes_sent) / semi.first.bytes_sent;
    const double rounds = static_cast<double>(mal.first.rounds) / semi.first.rounds;
    EXPECT_LT(bytes, 2.5) << c.n << "x" << c.m;
    std::printf("%dx%d+%d %s %s %s: malicious/semi-honest bytes %.2f rounds %.2f\n", c.n, c.m,
                c.helpers, c.argmax == ArgmaxMethod::kTournament ? "tournament" : "all-pairs",
                c.squares == SquareOpening::kDirect ? "direct" : "reduced",
                c.relay == Relay::kKing ? "king" : "all-to-all", bytes, rounds);
  }
}

// Past 12 computing peers the engine has no PRSS: the same auctions, verified, with interactive
// randomness (forced here at 3 to 5 parties), give the semi-honest tasks (the paper's auction:
// an epsilon-optimal assignment).
TEST(MaliciousAuction, InteractiveRandomnessIsVerifiedToo) {
  for (const Config& c : InteractiveConfigs()) {
    AuctionRun mal = RunConfig(c, Security::kMalicious);
    for (const Status& s : mal.status) ASSERT_TRUE(s.ok()) << s.ToString();
    EXPECT_GT(mal.first.verifications, 0u);
    EXPECT_GT(mal.first.verified_inputs, 0u);  // at least the MAC key and the random sharings
    if (c.algorithm == AuctionAlgorithm::kPaper) {
      EXPECT_GE(Total(c.values, mal.tasks), Optimum(c.values) - c.n);
      continue;
    }
    EXPECT_EQ(Total(c.values, mal.tasks), Optimum(c.values)) << c.n << "x" << c.m;
    EXPECT_EQ(mal.tasks, RunConfig(c, Security::kSemiHonest).tasks);
  }
}

// kKing has no rounds in the all-to-all configurations: drawn there, the trial is drawn again.
const CheatPhase kPhases[] = {CheatPhase::kInput, CheatPhase::kMul,  CheatPhase::kReshare,
                              CheatPhase::kKing,  CheatPhase::kOpen, CheatPhase::kBits,
                              CheatPhase::kMatch, CheatPhase::kOutput};
const char* PhaseName(CheatPhase p) { return CheatPhaseName(p); }

int Trials() {
  const char* env = std::getenv("PRIVAUCTION_CHEAT_TRIALS");
  // scripts/test-cross scales the auction tests down under qemu (PRIVAUCTION_AUCTION_SCALE).
  const char* scale = std::getenv("PRIVAUCTION_AUCTION_SCALE");
  // (60: at 150 the armhf stage spent 100 s here, most of it counting each configuration's
  // rounds per phase.)
  if (env == nullptr && scale != nullptr && std::atof(scale) < 1) return 60;
#ifdef PRIVAUCTION_SANITIZE_BUILD
  const int fallback = 150;  // the sanitizers make every run several times slower
#else
  const int fallback = 1000;
#endif
  return env != nullptr ? std::atoi(env) : fallback;
}

// >= 1000 randomised cheats (PRIVAUCTION_CHEAT_TRIALS; 150 under the sanitizers, 60 under
// qemu): 0 wrong tasks delivered to honest robots in malicious mode; in semi-honest mode some
// are.
TEST(MaliciousAuction, RandomisedCheatsNeverDeliverAWrongTask) {
  const std::vector<Config> configs = AllConfigs();
  // What honest runs give: malicious mode (what a cheat must not change) and semi-honest mode
  // (the contrast's reference). They are the same for the Bertsekas auction; the paper's
  // auction breaks ties with random noise, which the modes draw differently.
  std::vector<std::vector<std::optional<int>>> baseline, semi_baseline;
  for (const Config& c : configs) {
    semi_baseline.push_back(RunConfig(c, Security::kSemiHonest).tasks);
    baseline.push_back(c.algorithm == AuctionAlgorithm::kPaper
                           ? RunConfig(c, Security::kMalicious).tasks
                           : semi_baseline.back());
  }
  // Rounds of each phase each party takes part in, per config (measured with a cheat that
  // never fires).
  std::map<std::tuple<size_t, int, int>, uint64_t> rounds_of;
  auto rounds = [&](size_t k, int party, CheatPhase phase) {
    auto key = std::make_tuple(k, party, static_cast<int>(phase));
    auto it = rounds_of.find(key);
    if (it != rounds_of.end()) return it->second;
    TestCheat never;
    never.phase = phase;
    never.occurrence = ~uint64_t{0};
    const uint64_t count = RunConfig(configs[k], Security::kMalicious, party, never).cheater.test_cheat_rounds;
    rounds_of[key] = count;
    return count;
  };
  std::mt19937_64 g(99);
  const int trials = Trials();
  int fired = 0, fired_harmless = 0, detected = 0, no_effect = 0, semi_runs = 0, semi_wrong = 0;
  std::map<std::string, std::pair<int, int>> by_kind;  // trials, detected
  std::map<std::string, int> detected_by_phase;
  for (int trial = 0; trial < trials; ++trial) {
    const size_t k = g() % configs.size();
    const Config& c = configs[k];
    const int N = c.n + c.helpers;
    const int party = static_cast<int>(g() % N);
    const CheatPhase phase = kPhases[g() % std::size(kPhases)];
    const uint64_t available = rounds(k, party, phase);
    if (available == 0) {
      --trial;  // this party never takes part in that phase (a helper's input, a non-resharer)
      continue;
    }
    TestCheat cheat;
    cheat.phase = phase;
    cheat.occurrence = g() % available;
    cheat.element = g();
    cheat.delta = 1 + g() % (~uint64_t{0} - 1);
    cheat.victim = g() % 2 ? -1 : static_cast<int>(g() % N);
    AuctionRun run = RunConfig(c, Security::kMalicious, party, cheat);
    ASSERT_EQ(run.status.size(), static_cast<size_t>(N));
    if (run.cheater.test_cheats > 0) ++fired;
    int honest_ok = 0, honest_integrity = 0;
    for (int i = 0; i < N; ++i) {
      if (i == party) continue;
      if (run.status[i].ok()) {
        ++honest_ok;
        if (i < c.n) {
          ASSERT_EQ(run.tasks[i], baseline[k][i])
              << "undetected: party " << party << " cheated at " << PhaseName(phase) << " round "
              << cheat.occurrence << ", robot " << i << " got a wrong task";
        }
      } else {
        const auto& info = run.status[i].abort_info();
        if (info && info->cause == StatusCode::kIntegrity) {
          ++honest_integrity;
          EXPECT_NE(run.status[i].message().find("integrity check failed"), std::string::npos);
        } else {
          ADD_FAILURE() << "honest party " << i << " aborted for another reason: "
                        << run.status[i].ToString() << " (cheat at " << PhaseName(phase) << ")";
        }
      }
    }
    auto& kind = by_kind[c.randomness == RandomnessMode::kInteractive
                             ? "interactive randomness"
                         : c.algorithm != AuctionAlgorithm::kPaper
                             ? (c.committee.empty() ? "bertsekas, all robots"
                                                    : "bertsekas, committee mode")
                             : (c.match == MatchTest::kExact ? "the paper's auction, exact match"
                                                             : "the paper's auction, schwartz-zippel")];
    ++kind.first;
    kind.second += honest_integrity > 0 ? 1 : 0;
    if (honest_integrity > 0) {
      ++detected;
      ++detected_by_phase[PhaseName(phase)];
    } else {
      ++no_effect;
    }
    // A cheat can fire without effect: an error in the share of a party that never reshares
    // nor opens that value (a non-resharer's share of a product) changes nothing anyone sees.
    if (honest_integrity == 0 && run.cheater.test_cheats > 0) ++fired_harmless;
    // The contrast, on the product cheats: the same error made small and consistent (the
    // additive attack), in semi-honest mode.
    if ((phase == CheatPhase::kMul || phase == CheatPhase::kReshare) && trial % 2 == 0) {
      TestCheat small = cheat;
      small.victim = -1;
      small.delta = 1 + g() % 4;
      AuctionRun semi = RunConfig(c, Security::kSemiHonest, party, small);
      ++semi_runs;
      bool wrong = false;
      for (int i = 0; i < c.n; ++i) {
        if (i != party && semi.status[i].ok() && semi.tasks[i] != semi_baseline[k][i]) {
          wrong = true;
        }
      }
      if (wrong) ++semi_wrong;
    }
  }
  EXPECT_GT(detected, trials / 2);
  std::printf("auction cheats: %d trials, %d fired (%d of them without effect), %d detected "
              "(integrity abort), %d without effect, 0 wrong tasks; semi-honest contrast: %d of "
              "%d runs delivered a wrong task undetected\n",
              trials, fired, fired_harmless, detected, no_effect, semi_wrong, semi_runs);
  for (const auto& [name, count] : detected_by_phase) std::printf("  detected at %s: %d\n", name.c_str(), count);
  for (const auto& [name, count] : by_kind) {
    std::printf("  %s: %d trials, %d detected\n", name.c_str(), count.first, count.second);
  }
}

// The documented contrast: a small consistent error in one reshared sum (the additive attack)
// that gives honest robots a wrong task in semi-honest mode, undetected, and is caught in
// malicious mode. Searched for over the sums' rounds of the first configurations (bounded).
TEST(MaliciousAuction, TheAdditiveAttackThatWorksInSemiHonestModeIsCaught) {
  const std::vector<Config> configs = Configs();
  for (size_t k = 0; k < 8; ++k) {
    const Config& c = configs[k];
    const AuctionRun honest = RunConfig(c, Security::kSemiHonest);
    const std::vector<std::optional<int>>& right = honest.tasks;
    // Most attempts diverge (a wrong comparison that never settles) and would run to the cap of
    // 50 iterations; an attack that delivers wrong tasks ends like an honest run.
    const int cap = 2 * honest.iterations + 4;
    for (CheatPhase phase : {CheatPhase::kMul, CheatPhase::kReshare}) {
      for (uint64_t round = 0; round < 40; ++round) {
        for (uint64_t delta : {1, 2}) {
          TestCheat cheat;
          cheat.phase = phase;
          cheat.occurrence = round;
          cheat.delta = delta;
          AuctionRun semi = RunConfig(c, Security::kSemiHonest, 0, cheat, cap);
          bool wrong = false;
          for (int i = 1; i < c.n; ++i) {
            if (semi.status[i].ok() && semi.tasks[i] != right[i]) wrong = true;
          }
          if (!wrong) continue;
          std::printf("%dx%d: party 0 adds %llu to %s round %llu: semi-honest gives honest "
                      "robots wrong tasks, undetected\n",
                      c.n, c.m, static_cast<unsigned long long>(delta), PhaseName(phase),
                      static_cast<unsigned long long>(round));
          AuctionRun mal = RunConfig(c, Security::kMalicious, 0, cheat);
          for (int i = 1; i < c.n + c.helpers; ++i) {
            ASSERT_FALSE(mal.status[i].ok()) << "malicious mode missed the attack";
            ASSERT_TRUE(mal.status[i].abort_info() &&
                        mal.status[i].abort_info()->cause == StatusCode::kIntegrity)
                << mal.status[i].ToString();
          }
          std::printf("  malicious mode: %s\n", mal.status[1].message().c_str());
          return;
        }
      }
    }
  }
  FAIL() << "no additive attack changed a task in semi-honest mode";
}

}  // namespace
}  // namespace privauction
