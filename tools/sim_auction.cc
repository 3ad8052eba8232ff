#include "sim_auction.h"

#include <algorithm>
#include <map>
#include <mutex>

#include "instances.h"
#include "privauction/committee.h"
#include "privauction/cost_model.h"
#include "privauction/in_memory_transport.h"
#include "privauction/local_cluster.h"
#include "privauction/testkit/loopback_fleet.h"
#include "privauctiond/net/session_setup.h"

namespace privauction::sim {

Result<std::vector<std::vector<int64_t>>> ParseAuctionInput(const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& ex) {
    return Status::InvalidArgument("input is not valid JSON (error at byte " +
                                   std::to_string(ex.byte) + ")");
  }
  if (!j.is_object() || !j.contains("values") || !j["values"].is_array()) {
    return Status::InvalidArgument("input must be an object {\"values\": [[...], ...]}");
  }
  std::vector<std::vector<int64_t>> values;
  size_t r = 0;
  for (const auto& row : j["values"]) {
    if (!row.is_array()) {
      return Status::InvalidArgument("values[" + std::to_string(r) + "] is not an array");
    }
    std::vector<int64_t> out;
    size_t c = 0;
    for (const auto& v : row) {
      if (!v.is_number_integer()) {
        return Status::InvalidArgument("values[" + std::to_string(r) + "][" + std::to_string(c) +
                                       "] is not an integer");
      }
      out.push_back(v.get<int64_t>());
      ++c;
    }
    values.push_back(std::move(out));
    ++r;
  }
  if (values.empty()) return Status::InvalidArgument("no robots: \"values\" is empty");
  return values;
}

std::vector<int64_t> BertsekasSchedule(const AuctionRunOptions& o, int n, int m, int ell) {
  AuctionParams p = o.params;
  p.ell = ell;
  p.epsilon_scaled.clear();
  const std::vector<int64_t> standard = BertsekasEpsilons(p, n, m);
  if (!o.epsilon_start && o.theta == 0) return standard;
  const int64_t theta = o.theta > 1 ? o.theta : o.params.schedule.theta;
  std::vector<int64_t> s;
  int64_t eps = o.epsilon_start ? std::max<int64_t>(1, *o.epsilon_start) : standard.front();
  while (true) {
    s.push_back(eps);
    if (eps == 1) break;
    eps = std::max<int64_t>(1, eps / theta);
  }
  return s;
}

// The public description of this auction that every party checks at session set-up.
Result<privauctiond::net::SessionProposal> ProposalFor(const AuctionRunOptions& o,
                                                       const AuctionParams& params,
                                                       const std::vector<std::string>& ids,
                                                       int n, int m, uint64_t session,
                                                       Relay relay) {
  PA_RETURN_IF_ERROR(privauctiond::net::RefuseTestHooks(params));
  privauctiond::net::SessionProposal p;
  p.session_id = session;
  p.parties = ids;
  auto add = [&](const std::string& k, const std::string& v) { p.params.emplace_back(k, v); };
  add("engine", std::to_string(kEngineRevision));
  add("algorithm", params.algorithm == AuctionAlgorithm::kBertsekas ? "bertsekas" : "paper");
  add("p", Field::Mersenne127().ToDecimal());
  add("ell", params.derive_ell ? "derived" : std::to_string(params.ell));
  add("kappa", std::to_string(params.kappa));
  add("max_value_bits", std::to_string(params.ell));
  std::string schedule = params.derive_ell ? "derived" : "";
  for (int64_t e : params.epsilon_scaled) schedule += (schedule.empty() ? "" : ",") + std::to_string(e);
  add("epsilon_schedule", schedule);
  add("bertsekas_tuning", BertsekasTuningText(params.bertsekas));
  add("epsilon", std::to_string(params.epsilon));
  add("match", params.match == MatchTest::kExact ? "exact" : "schwartz-zippel");
  add("k", std::to_string(params.sz_trials));
  add("sz_entries", params.sz_full_field ? "full" : "small");
  add("max_iterations", std::to_string(params.max_iterations));
  add("fixed_iterations", std::to_string(params.fixed_iterations));
  add("robots", std::to_string(n));
  add("helpers", std::to_string(o.helpers));
  if (!o.committee.empty()) {
    std::string members;
    for (int k : o.committee) members += (members.empty() ? "" : ",") + ids[k];
    add("committee", members);
  }
  add("randomness", std::to_string(static_cast<int>(o.randomness)));
  add("prf", PrfKindName(o.prf));
  add("variants", VariantsText(relay, params.variants));
  // The simulator's tasks are anonymous: the public task list is just their count.
  p.task_hash = privauctiond::net::TaskListHash("tasks:" + std::to_string(m));
  return p;
}

Result<AuctionParams> PrepareParams(const AuctionRunOptions& o) {
  if (o.derive_ell && (o.epsilon_start || o.theta != 0)) {
    return Status::InvalidArgument(
        "--ell derived needs the default epsilon schedule (no --epsilon-start, --theta)");
  }
  const int ell = o.derive_ell ? o.ell_ceiling : o.ell ? *o.ell : BitsForValues(o.values);
  PA_RETURN_IF_ERROR(ValidateAuctionInput(o.values, ell));
  const int n = static_cast<int>(o.values.size());
  const int m = static_cast<int>(o.values[0].size());
  AuctionParams params = o.params;
  params.ell = ell;
  params.derive_ell = o.derive_ell;
  if (params.algorithm == AuctionAlgorithm::kBertsekas) {
    // A derived range: the engine makes the schedule from the opened range.
    if (!o.derive_ell) params.epsilon_scaled = BertsekasSchedule(o, n, m, ell);
    // Explicit values from here on: the JSON and the session proposal show what ran.
    params.bertsekas = ResolveTuning(params.bertsekas, n, m);
  }
  return params;
}

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

Result<std::vector<PartyOutcome>> RunOverLoopbackTls(const AuctionRunOptions& o,
                                                     const ClusterOptions& copts,
                                                     const AuctionParams& params, int n, int m,
                                                     const PartyBody& body,
                                                     const ClientBody& client_body,
                                                     nlohmann::json* report) {
  privauction::testkit::LoopbackFleetOptions fo;
  fo.parties = copts.parties;
  fo.committee = copts.committee;  // clients link to the members only, as daemons do
  if (o.delay_ms > 0 || o.jitter_ms > 0) {
    privauction::testkit::RelayOptions ro;
    ro.one_way_delay = std::chrono::microseconds(static_cast<int64_t>(o.delay_ms * 1000));
    ro.jitter = std::chrono::microseconds(static_cast<int64_t>(o.jitter_ms * 1000));
    ro.seed = o.seed;
    fo.relay = ro;
  }
  // Refused before the fleet starts: a fleet torn down at once logs its links going down, and
  // the refusal must be the one line on stderr.
  PA_RETURN_IF_ERROR(privauctiond::net::RefuseTestHooks(params));
  const auto t0 = std::chrono::steady_clock::now();
  PA_ASSIGN_OR_RETURN(auto fleet, privauction::testkit::LoopbackFleet::Start(fo));
  const double start_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  PA_ASSIGN_OR_RETURN(const privauctiond::net::SessionProposal proposal,
                      ProposalFor(o, params, fleet->ids(), n, m, copts.engine.session,
                                  copts.engine.relay));
  std::vector<double> setup_ms(copts.parties, 0);
  auto setup = [&](int party, Transport& t) -> Status {
    const auto s0 = std::chrono::steady_clock::now();
    // Committee mode: a client exchanges proposals with the members only (as in the daemon).
    const auto& c = copts.committee;
    const bool client = !c.empty() && std::find(c.begin(), c.end(), party) == c.end();
    Status s = privauctiond::net::AgreeOnSession(t, proposal, s0 + std::chrono::seconds(30),
                                                 client ? c : std::vector<int>{});
    setup_ms[party] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s0).count();
    return s;
  };
  PA_ASSIGN_OR_RETURN(std::vector<PartyOutcome> outs,
                      RunParties(Field::Mersenne127(), copts, fleet->transports(), body, setup,
                                 client_body));
  const std::vector<double> hs = fleet->handshake_ms();
  uint64_t wire_bytes = 0;
  for (int i = 0; i < fleet->parties(); ++i) {
    uint64_t sent = 0;
    for (const auto& l : fleet->mesh(i).Links()) sent += l.bytes_sent;
    wire_bytes = std::max(wire_bytes, sent);
  }
  nlohmann::json r;
  r["links"] = hs.size();
  r["fleet_start_ms"] = start_ms;  // PKI, listeners, dialing, every link up
  r["connect_ms"] = fleet->connect_ms();
  r["handshake_ms"] = {{"min", *std::min_element(hs.begin(), hs.end())},
                       {"median", Median(hs)},
                       {"max", *std::max_element(hs.begin(), hs.end())}};
  r["session_setup_ms"] = *std::max_element(setup_ms.begin(), setup_ms.end());
  r["link_bytes_per_party"] = wire_bytes;  // framed bytes written to TLS, max over parties
  r["one_way_delay_ms"] = o.delay_ms;
  r["jitter_ms"] = o.jitter_ms;
  *report = r;
  return outs;
}

}  // namespace

Status ResolveVariants(const AuctionRunOptions& o, int parties, bool prss, AuctionParams* params,
                       EngineOptions* engine, nlohmann::json* report) {
  const int n = static_cast<int>(o.values.size()), m = static_cast<int>(o.values[0].size());
  VariantRequest request;
  if (o.relay != "auto" && !(request.relay = RelayFromName(o.relay))) {
    return Status::InvalidArgument("--relay must be auto, all-to-all or king");
  }
  if (o.argmax != "auto" && !(request.argmax = ArgmaxFromName(o.argmax))) {
    return Status::InvalidArgument("--argmax must be auto, all-pairs or tournament");
  }
  if (o.squares != "auto" && !(request.squares = SquaresFromName(o.squares))) {
    return Status::InvalidArgument("--squares must be auto, reduced or direct");
  }
  const CostShape shape = AuctionCostShape(*params, n, m, parties, prss, o.security);
  const VariantChoice choice = privauction::ResolveVariants(shape, o.link, request);
  engine->relay = choice.relay;
  params->variants = choice.variants;
  const IterationEstimate& est = choice.per_iteration;
  *report = {{"relay", RelayName(choice.relay)},
             {"argmax", ArgmaxName(choice.variants.argmax)},
             {"squares", SquaresName(choice.variants.squares)},
             {"chosen_by", request.automatic() ? "cost model" : "options"},
             {"estimate_per_iteration", {{"comparisons", est.comparisons},
                                         {"rounds", est.rounds},
                                         {"bytes_total", est.bytes_total},
                                         {"modelled_s", est.modelled_s}}}};
  if (shape.rows > 0 && params->algorithm == AuctionAlgorithm::kBertsekas) {
    // The rectangular auction's reverse clean-up runs only after a price war (quick phase
    // unfinished); one of its iterations costs this much.
    const RoundCost clean =
        RectangularCleanUpIterationCost(shape, choice.relay, choice.variants);
    (*report)["estimate_per_clean_up_iteration"] = {
        {"rounds", clean.rounds},
        {"bytes_total", clean.bytes},
        {"modelled_s", ModelledSeconds(o.link, clean.rounds, clean.bytes)}};
  }
  return Status::Ok();
}

namespace {

// What the parties' bodies record, under a lock.
struct SimResults {
  std::mutex mu;
  std::vector<std::optional<int>> tasks;
  int iterations = 0;
  int value_bits = 0;  // the range the members ran at (derived or given)
  std::vector<std::vector<std::vector<int64_t>>> perturbation;
};

// Checks the whole set-up once, publicly, before any party starts, and resolves the variants
// for the engine's parties (the committee's size in committee mode).
Status CheckAndChooseVariants(const AuctionRunOptions& o, int n, int m, ClusterOptions* copts,
                              AuctionParams* params, nlohmann::json* variants) {
  const int C = o.committee.empty() ? copts->parties : static_cast<int>(o.committee.size());
  if (!o.committee.empty()) {
    PA_RETURN_IF_ERROR(CheckCommittee(o.committee, copts->parties));
    copts->committee = o.committee;
  }
  PA_ASSIGN_OR_RETURN(Shamir shamir, Shamir::Create(Field::Mersenne127(), C, (C - 1) / 2));
  InMemoryNetwork dummy_net(copts->parties);
  Prg rng = Prg::FromSeed(0);
  EngineOptions eo = copts->engine;
  eo.committee = copts->committee;
  Engine probe(shamir, dummy_net.endpoint(o.committee.empty() ? 0 : o.committee[0]), rng, eo);
  PA_RETURN_IF_ERROR(CheckAuctionSetup(probe, AuctionShape{n, m}, *params));
  if (params->algorithm == AuctionAlgorithm::kBertsekas) {
    PA_RETURN_IF_ERROR(ResolveVariants(o, C, probe.uses_prss(), params, &copts->engine, variants));
  } else if (o.relay != "auto") {
    // The paper's auction has no cost model: the relay is all-to-all unless one is named.
    const std::optional<Relay> relay = RelayFromName(o.relay);
    if (!relay) return Status::InvalidArgument("--relay must be auto, all-to-all or king");
    copts->engine.relay = *relay;
  }
  return Status::Ok();
}

// The largest bytes sent and received over the parties of one kind.
nlohmann::json TrafficOf(const std::vector<PartyOutcome>& outs, bool clients) {
  uint64_t sent = 0, received = 0;
  for (const auto& out : outs) {
    if (out.client != clients) continue;
    sent = std::max(sent, out.total_stats.bytes_sent);
    received = std::max(received, out.total_stats.bytes_received);
  }
  return {{"sent", sent}, {"received", received}};
}

// Every reveal, aggregated by (label, receiver), from the first computing party's log (all
// log the same). Client inputs are counted apart: nothing is opened by them.
void AddReveals(const std::vector<PartyOutcome>& outs, nlohmann::json& j) {
  const PartyOutcome* first = nullptr;
  for (const auto& out : outs) {
    if (!out.client) {
      first = &out;
      break;
    }
  }
  std::map<std::pair<std::string, int>, uint64_t> agg;
  std::vector<std::pair<std::string, int>> order;
  uint64_t client_inputs = 0;
  for (const auto& r : first->reveals) {
    if (r.input) {
      ++client_inputs;
      continue;
    }
    auto key = std::make_pair(r.label, r.to);
    if (agg.count(key) == 0) order.push_back(key);
    agg[key] += r.count;
  }
  nlohmann::json revealed = nlohmann::json::array();
  for (const auto& key : order) {
    nlohmann::json item{{"label", key.first}, {"count", agg[key]}};
    if (key.second < 0) item["to"] = "all"; else item["to"] = key.second;
    revealed.push_back(item);
  }
  j["revealed"] = revealed;
  if (client_inputs > 0) j["client_inputs"] = client_inputs;
}

// Rounds, messages and bytes (doc/protocols.md, "Traffic"); in committee mode also split by
// kind of party.
// Per phase (Engine::PhaseCosts, in order): the most rounds any member ran in it, the bytes all
// members sent in it, and its modelled time on o.link.
nlohmann::json PhaseTraffic(const AuctionRunOptions& o, const std::vector<PartyOutcome>& outs) {
  std::vector<std::string> order;
  std::map<std::string, std::pair<uint64_t, uint64_t>> by;  // rounds, bytes
  for (const auto& out : outs) {
    for (const PhaseCost& c : out.phases) {
      if (!by.count(c.phase)) order.push_back(c.phase);
      auto& [rounds, bytes] = by[c.phase];
      rounds = std::max(rounds, c.rounds);
      bytes += c.bytes_sent;
    }
  }
  nlohmann::json phases = nlohmann::json::array();
  for (const std::string& name : order) {
    const auto& [rounds, bytes] = by[name];
    phases.push_back({{"phase", name}, {"rounds", rounds}, {"bytes_total", bytes},
                      {"modelled_s", ModelledSeconds(o.link, rounds, bytes)}});
  }
  return phases;
}

void AddTraffic(const AuctionRunOptions& o, const std::vector<PartyOutcome>& outs, int iterations,
                nlohmann::json& j) {
  uint64_t rounds = 0, messages = 0, bytes = 0, bytes_total = 0;
  uint64_t prf = 0, prf_total = 0, prg = 0, prg_total = 0;
  double ms = 0;
  for (const auto& out : outs) {
    rounds = std::max(rounds, out.total_stats.rounds);
    messages = std::max(messages, out.total_stats.messages_sent);
    bytes = std::max(bytes, out.total_stats.bytes_sent);
    bytes_total += out.total_stats.bytes_sent;
    prf = std::max(prf, out.total_stats.prf_bytes);
    prf_total += out.total_stats.prf_bytes;
    prg = std::max(prg, out.total_stats.prg_bytes);
    prg_total += out.total_stats.prg_bytes;
    ms = std::max(ms, out.op_ms);
  }
  j["rounds"] = rounds;
  j["messages_per_party"] = messages;
  j["bytes_per_party"] = bytes;  // the most any one party sent
  j["bytes_total"] = bytes_total;  // all parties together: what shares the channel
  // Keystream drawn (EngineStats): the keyed PRFs, and each party's own Prg; the most any one
  // party drew, and all parties together.
  j["prf"] = PrfKindName(o.prf);
  j["prf_bytes_per_party"] = prf;
  j["prf_bytes_total"] = prf_total;
  j["prg_bytes_per_party"] = prg;
  j["prg_bytes_total"] = prg_total;
  if (!o.committee.empty()) {
    const nlohmann::json members = TrafficOf(outs, false), clients = TrafficOf(outs, true);
    j["bytes_per_committee_member"] = members["sent"];
    j["bytes_received_per_committee_member"] = members["received"];
    j["bytes_per_client"] = clients["sent"];
    j["bytes_received_per_client"] = clients["received"];
  }
  j["link"] = {{"rtt_ms", o.link.rtt_ms}, {"mbit", o.link.mbit}};
  j["modelled_s"] = ModelledSeconds(o.link, rounds, bytes_total);
  j["wall_ms"] = ms;
  j["rounds_per_iteration"] = iterations > 0 ? static_cast<double>(rounds) / iterations : 0.0;
  j["phases"] = PhaseTraffic(o, outs);
}

// The range the run used and its schedule: a derived range is checked against the plaintext
// rule (BitsForValues) and the reference runs at the plaintext one.
// The plaintext reference run of the same auction (same schedule and tuning).
Result<PlainAuctionResult> ReferenceRun(const AuctionRunOptions& o, const AuctionParams& params,
                                        const SimResults& res) {
  const int n = static_cast<int>(o.values.size());
  const int m = static_cast<int>(o.values[0].size());
  const int ell = params.derive_ell ? BitsForValues(o.values) : params.ell;
  const std::vector<int64_t> schedule =
      params.derive_ell ? BertsekasSchedule(o, n, m, ell) : params.epsilon_scaled;
  return params.algorithm == AuctionAlgorithm::kBertsekas
             ? PlainBertsekasWithSchedule(o.values, ell, schedule, params.max_iterations,
                                          params.bertsekas)
             : PlainPaper(o.values, ell, res.perturbation, params.perturbation_bits,
                          params.epsilon, params.max_iterations);
}

void AddReference(const AuctionRunOptions& o, const AuctionParams& params, SimResults& res,
                  nlohmann::json& j) {
  const int n = static_cast<int>(o.values.size());
  const int ell = params.derive_ell ? BitsForValues(o.values) : params.ell;
  Result<PlainAuctionResult> ref = ReferenceRun(o, params, res);
  // In fixed-iteration mode the run lasts the public count; the assignment must still agree.
  bool match = ref.ok() && (params.fixed_iterations > 0 || ref->iterations == res.iterations) &&
               res.value_bits == ell;
  if (params.derive_ell) j["reference_ell"] = ell;
  if (ref.ok()) j["reference_iterations"] = ref->iterations;
  if (ref.ok()) {
    for (int i = 0; i < n; ++i) {
      const int want = ref->assignment[i];
      const auto& got = res.tasks[i];
      if ((want < 0 && got) || (want >= 0 && (!got || *got != want))) match = false;
    }
  }
  j["reference_match"] = match;
  int64_t total = 0;
  for (int i = 0; i < n; ++i) {
    if (res.tasks[i]) total += o.values[i][*res.tasks[i]];
  }
  j["total_value"] = total;
}

// The test hook's report: what every honest party got while party test_cheat_party cheated.
// An honest robot with a task other than the reference's is a cheat that went undetected.
nlohmann::json CheatReport(const AuctionRunOptions& o, const AuctionParams& params,
                           const SimResults& res, const std::vector<PartyOutcome>& outs) {
  const int n = static_cast<int>(o.values.size());
  const Result<PlainAuctionResult> ref = ReferenceRun(o, params, res);
  int honest = 0, aborted = 0, integrity = 0, wrong = 0, right = 0;
  std::string example;
  for (size_t i = 0; i < outs.size(); ++i) {
    if (static_cast<int>(i) == o.test_cheat_party) continue;
    ++honest;
    const Status& s = outs[i].status;
    if (!s.ok()) {
      ++aborted;
      if (s.abort_info() && s.abort_info()->cause == StatusCode::kIntegrity) ++integrity;
      if (example.empty()) example = s.message();
      continue;
    }
    if (static_cast<int>(i) >= n) continue;  // a helper has no task
    const int want = ref.ok() ? ref->assignment[i] : -2;
    const auto& got = res.tasks[i];
    const bool same = (want < 0 && !got) || (want >= 0 && got && *got == want);
    (same ? right : wrong) += 1;
  }
  const auto& cheater = outs[static_cast<size_t>(o.test_cheat_party)];
  return {{"party", o.test_cheat_party},
          {"applied", cheater.total_stats.test_cheats > 0},
          {"honest_parties", honest},
          {"honest_aborted", aborted},
          {"honest_integrity_aborts", integrity},
          {"honest_right_tasks", right},
          {"honest_wrong_tasks", wrong},
          {"abort", example}};
}

// The test hook: party o.test_cheat_party (one of `parties`) cheats as o.test_cheat says.
Status SetTestCheat(const AuctionRunOptions& o, int parties, ClusterOptions* copts) {
  if (o.test_cheat_party < 0) return Status::Ok();
  if (o.test_cheat_party >= parties) {
    return Status::InvalidArgument("--test-cheat-party must name a party (0.." +
                                   std::to_string(parties - 1) + ")");
  }
  copts->test_hooks.cheat_party = o.test_cheat_party;
  copts->test_hooks.cheat = o.test_cheat;
  return Status::Ok();
}

}  // namespace

Result<nlohmann::json> RunAuctionSim(const AuctionRunOptions& o) {
  const int n = static_cast<int>(o.values.size());
  PA_ASSIGN_OR_RETURN(AuctionParams params, PrepareParams(o));
  const int m = static_cast<int>(o.values[0].size());
  if (params.algorithm == AuctionAlgorithm::kPaper && o.check_reference) {
    params.test_hooks.reveal_perturbation = true;
  }
  if (o.helpers < 0 || o.helpers > 32) return Status::InvalidArgument("--helpers must be 0..32");

  ClusterOptions copts;
  copts.parties = n + o.helpers;
  copts.seed = o.seed;
  copts.engine.randomness = o.randomness;
  copts.engine.prf = o.prf;
  copts.engine.security = o.security;
  PA_RETURN_IF_ERROR(SetTestCheat(o, copts.parties, &copts));
  copts.engine.session = o.seed;
  copts.engine.receive_timeout = std::chrono::milliseconds(120000);
  nlohmann::json variants;
  PA_RETURN_IF_ERROR(CheckAndChooseVariants(o, n, m, &copts, &params, &variants));
  if (o.plan_only) {
    const int C = o.committee.empty() ? n + o.helpers : static_cast<int>(o.committee.size());
    return nlohmann::json{{"plan_only", true}, {"robots", n},          {"tasks", m},
                          {"helpers", o.helpers}, {"parties", n + o.helpers},
                          {"committee", o.committee}, {"threshold", (C - 1) / 2},
                          {"security", SecurityName(o.security)}, {"variants", variants}};
  }
  SimResults res;
  res.tasks.resize(n);
  // Any computing party's iteration count and opened noise (all have the same); each robot's
  // own task.
  auto record = [&](int party, const AuctionOutcome& out, bool member) {
    std::lock_guard<std::mutex> lock(res.mu);
    if (party < n) res.tasks[party] = out.task;
    if (member && res.perturbation.empty()) res.perturbation = out.perturbations;
    if (member || res.iterations == 0) res.iterations = out.iterations;
    if (member) res.value_bits = out.value_bits;
  };
  auto body = [&](PartyContext& ctx) -> Status {
    Engine& e = ctx.engine();
    const int me = e.endpoint(e.self());
    const std::vector<int64_t> row = me < n ? o.values[me] : std::vector<int64_t>{};
    ctx.BeginOp();
    PA_ASSIGN_OR_RETURN(AuctionOutcome out, RunAuction(e, AuctionShape{n, m}, params, row));
    ctx.EndOp();
    record(me, out, true);
    return Status::Ok();
  };
  auto client_body = [&](CommitteeClient& c) -> Status {
    PA_ASSIGN_OR_RETURN(AuctionOutcome out,
                        RunAuctionClient(c, AuctionShape{n, m}, params, o.values[c.self()]));
    record(c.self(), out, false);
    return Status::Ok();
  };
  nlohmann::json tls_report;
  std::vector<PartyOutcome> outs;
  if (o.transport == "memory") {
    PA_ASSIGN_OR_RETURN(outs, RunLocalCluster(Field::Mersenne127(), copts, body, client_body));
  } else if (o.transport == "tls") {
    PA_ASSIGN_OR_RETURN(
        outs, RunOverLoopbackTls(o, copts, params, n, m, body, client_body, &tls_report));
  } else {
    return Status::InvalidArgument("transport must be memory or tls");
  }
  if (o.test_cheat_party >= 0) {
    nlohmann::json report = CheatReport(o, params, res, outs);
    return nlohmann::json{{"test_cheat", report},
                          {"security", SecurityName(o.security)},
                          {"no_wrong_task", report["honest_wrong_tasks"] == 0}};
  }
  for (const auto& out : outs) {
    if (!out.status.ok()) return out.status;
  }

  nlohmann::json j;
  j["transport"] = o.transport;
  if (!tls_report.is_null()) j["tls"] = tls_report;
  nlohmann::json assignment = nlohmann::json::array();
  for (const auto& t : res.tasks) {
    if (t) assignment.push_back(*t); else assignment.push_back(nullptr);
  }
  j["assignment"] = assignment;
  j["iterations"] = res.iterations;
  AddTraffic(o, outs, res.iterations, j);
  j["algorithm"] = params.algorithm == AuctionAlgorithm::kBertsekas ? "bertsekas" : "paper";
  j["robots"] = n;
  j["tasks"] = m;
  j["helpers"] = o.helpers;
  j["parties"] = n + o.helpers;
  j["security"] = SecurityName(o.security);
  const int C = o.committee.empty() ? n + o.helpers : static_cast<int>(o.committee.size());
  j["threshold"] = (C - 1) / 2;
  if (!o.committee.empty()) {
    j["committee"] = o.committee;
    j["clients"] = n + o.helpers - C;
  }
  j["ell"] = res.value_bits;  // derived: what the parties opened
  j["ell_derived"] = params.derive_ell;
  if (params.derive_ell) j["ell_ceiling"] = params.ell;
  for (const auto& out : outs) {
    if (!out.client) {
      j["randomness"] = out.uses_prss ? "prss" : "interactive";
      break;
    }
  }
  if (!variants.is_null()) j["variants"] = variants;
  if (params.algorithm == AuctionAlgorithm::kBertsekas) {
    j["epsilon_schedule"] = params.derive_ell ? BertsekasSchedule(o, n, m, res.value_bits)
                                              : params.epsilon_scaled;
    j["bertsekas"] = {{"mean_start", params.bertsekas.mean_start},
                      {"start_sweeps", params.bertsekas.start_sweeps},
                      {"reverse_after", params.bertsekas.reverse_after},
                      {"rectangular", params.bertsekas.rectangular == 1}};
  }
  AddReveals(outs, j);
  if (o.check_reference) AddReference(o, params, res, j);
  return j;
}

}  // namespace privauction::sim
