#include "privauctiond/auction_run.h"

#include <algorithm>
#include <chrono>
#include <functional>

#include "privauction/auction_plain.h"
#include "privauction/committee.h"
#include "privauction/cost_model.h"
#include "privauction/engine.h"
#include "privauction/field.h"
#include "privauction/random.h"
#include "privauction/shamir.h"
#include "privauction/wire.h"
#include "privauctiond/control_message.h"  // kDerivedValueBits

namespace privauctiond {

using privauction::AuctionParams;
using privauction::Status;
using privauction::StatusCode;

namespace {

int ComputingPeers(const PartyOrder& order) {
  return order.committee.empty() ? static_cast<int>(order.ids.size())
                                 : static_cast<int>(order.committee.size());
}

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ",") + s;
  return out;
}


std::string WhatHappened(StatusCode cause) {
  switch (cause) {
    case StatusCode::kUnavailable: return "lost (link down or peer stopped)";
    case StatusCode::kDeadlineExceeded:
      return "made no progress within the progress bound (alive but stuck), or the receive "
             "ceiling passed";
    case StatusCode::kDataLoss: return "sent a malformed or inconsistent message";
    case StatusCode::kInvalidArgument: return "refused its input or the parameters";
    case StatusCode::kIntegrity:
      return "found that a party deviated from the protocol (malicious security's integrity "
             "check)";
    default: return std::string("failed (") + privauction::StatusCodeName(cause) + ")";
  }
}

}  // namespace

AuctionParams JobParams(const AuctionConfig& config, const AuctionJob& job) {
  AuctionParams params = AuctionParamsFor(config);
  if (job.value_bits == kDerivedValueBits) {
    params.derive_ell = true;  // ell stays the fleet's value_bits, the ceiling
  } else {
    params.ell = job.value_bits;
  }
  return params;
}

bool FleetUsesPrss(const PartyOrder& order) {
  const int parties = ComputingPeers(order);
  return privauction::Engine::WouldUsePrss(privauction::EngineOptions{}, parties,
                                           (parties - 1) / 2);
}

privauction::Result<privauction::VariantChoice> FleetVariants(const PartyOrder& order,
                                                              const AuctionConfig& config,
                                                              const AuctionJob& job) {
  const AuctionParams params = JobParams(config, job);
  if (params.algorithm != privauction::AuctionAlgorithm::kBertsekas) {
    return privauction::VariantChoice{};
  }
  const int parties = ComputingPeers(order);
  privauction::VariantRequest request = config.variants;
  return privauction::ResolveVariants(
      privauction::AuctionCostShape(params, order.robots, job.tasks, parties,
                                    FleetUsesPrss(order),
                                    config.security),
      config.link,
      request);
}

net::SessionProposal FleetProposal(const PartyOrder& order, const AuctionConfig& config,
                                   const AuctionJob& job,
                                   const privauction::VariantChoice& variants) {
  const AuctionParams params = JobParams(config, job);
  const int n = order.robots, m = job.tasks;
  net::SessionProposal p;
  p.session_id = job.session;
  p.parties = order.ids;
  auto add = [&](const std::string& k, const std::string& v) { p.params.emplace_back(k, v); };
  std::vector<std::string> roles;
  for (PeerRole r : order.roles) roles.push_back(PeerRoleName(r));
  add("engine", std::to_string(privauction::kEngineRevision));
  add("auction", job.auction);
  add("roles", Join(roles));
  add("algorithm", params.algorithm == privauction::AuctionAlgorithm::kBertsekas ? "bertsekas"
                                                                                 : "paper");
  add("p", privauction::Field::Mersenne127().ToDecimal());
  add("ell", params.derive_ell ? "derived" : std::to_string(params.ell));
  add("kappa", std::to_string(params.kappa));
  // A derived range: the schedule follows from it and the shape (EpsilonSchedule).
  std::string schedule = params.derive_ell ? "derived" : "";
  if (!params.derive_ell) {
    for (int64_t e : privauction::BertsekasEpsilons(params, n, m)) {
      schedule += (schedule.empty() ? "" : ",") + std::to_string(e);
    }
  }
  add("epsilon_schedule", schedule);
  const privauction::BertsekasTuning t = privauction::ResolveTuning(params.bertsekas, n, m);
  add("bertsekas_tuning", privauction::BertsekasTuningText(t));
  add("epsilon", std::to_string(params.epsilon));
  add("match", params.match == privauction::MatchTest::kExact ? "exact" : "schwartz-zippel");
  add("k", std::to_string(params.sz_trials));
  add("perturbation_bits", std::to_string(params.perturbation_bits));
  add("max_iterations", std::to_string(params.max_iterations));
  add("fixed_iterations", std::to_string(params.fixed_iterations));
  add("max_tasks", std::to_string(config.max_tasks));
  add("max_value_bits", std::to_string(config.value_bits));
  add("robots", std::to_string(n));
  add("helpers", std::to_string(order.helpers));
  if (!order.committee.empty()) {
    std::vector<std::string> members;
    for (int c : order.committee) members.push_back(order.ids[c]);
    add("committee", Join(members));
  }
  add("task_count", std::to_string(m));
  add("randomness", "auto");
  add("prf", privauction::PrfKindName(config.prf));
  add("security", privauction::SecurityName(config.security));
  add("variants", privauction::VariantsText(variants.relay, variants.variants));
  p.task_hash = job.task_hash;
  return p;
}

std::string FleetAbortReason(const Status& s, const PartyOrder& order) {
  const auto& info = s.abort_info();
  if (!info) return s.message();  // set-up refusals, the iteration cap, ...: already public
  const int n = static_cast<int>(order.ids.size());
  const int c = info->culprit, r = info->reporter;
  const bool known_c = c >= 0 && c < n, known_r = r >= 0 && r < n;  // range-checked on arrival
  // Only the agreed abort and the public order go in: every party that agreed on it writes the
  // same text, whoever saw the event first. The reporter is always named: whom it blames is its
  // claim (any peer can send an abort naming anyone: doc/threat-model.md, "Hostile peers").
  const std::string at = "aborted at " + privauction::StepText(info->step) + ": ";
  if (!known_r) {
    return known_c ? at + order.ids[c] + " " + WhatHappened(info->cause)
                   : at + privauction::StatusCodeName(info->cause);
  }
  const std::string& who = order.ids[r];
  if (info->cause == StatusCode::kIntegrity && !known_c) {
    // The engine's text names the phase, the same on every party at that step.
    const std::string& m = s.message();
    const std::string mark = "integrity check failed at ";
    std::string where;
    if (const size_t b = m.find(mark); b != std::string::npos) {
      where = m.substr(b + mark.size(), m.find(" (reported", b) - b - mark.size());
    }
    return at + who + " reports that an integrity check failed" +
           (where.empty() ? "" : " at " + where) +
           ": a party deviated from the protocol (malicious security; the check does not say "
           "which)";
  }
  if (!known_c) return at + who + " reports " + privauction::StatusCodeName(info->cause);
  if (c == r) return at + who + " reports that it " + WhatHappened(info->cause);
  return at + who + " reports " + order.ids[c] + " " + WhatHappened(info->cause);
}

namespace {

// A failure another run could avoid: a peer lost or stuck (not a refusal, a malformed frame or
// the iteration cap, which would only come back).
bool LostOrStuck(const Status& s) {
  const StatusCode c = s.abort_info() ? s.abort_info()->cause : s.code();
  return c == StatusCode::kUnavailable || c == StatusCode::kDeadlineExceeded;
}

// Committee mode, a robot outside the committee: deal the row to the members, wait for the task.
AuctionRunReport RunAsClient(OrderedTransport& transport, const PartyOrder& order,
                             const AuctionConfig& config, const TimeoutConfig& timeouts,
                             const AuctionJob& job, const privauction::Shamir& shamir,
                             privauction::Prg& rng, const std::function<void()>& set_up,
                             const privauction::TestCheat& test_cheat) {
  AuctionRunReport rep;
  privauction::ClientOptions co;
  co.session = job.session;
  co.output_timeout = timeouts.receive;
  co.security = config.security;
  co.test_cheat = test_cheat;  // a test hook: only the test-only daemon binary sets one
  privauction::CommitteeClient client(shamir, transport, rng, order.committee, co);
  if (set_up) set_up();
  auto out = privauction::RunAuctionClient(client, privauction::AuctionShape{order.robots, job.tasks},
                                           JobParams(config, job), job.row);
  rep.status = out.status();
  rep.bytes_sent = client.stats().bytes_sent;
  rep.prg_bytes = client.stats().prg_bytes;
  if (out.ok()) {
    rep.task = out->task;
    rep.iterations = out->iterations;
    rep.value_bits = job.value_bits;  // a derived range stays with the members
  }
  return rep;
}

}  // namespace

AuctionRunReport RunFleetAuction(OrderedTransport& transport, const PartyOrder& order,
                                 const AuctionConfig& config, const TimeoutConfig& timeouts,
                                 const AuctionJob& job, RunProgress& progress,
                                 const std::function<std::string(int)>& link_error,
                                 const std::function<void()>& set_up,
                                 const privauction::TestCheat& test_cheat) {
  AuctionRunReport rep;
  const auto t0 = std::chrono::steady_clock::now();
  bool outputs_begun = false;
  auto fail = [&](const Status& s) {
    rep.status = s;
    // A helper has no output of its own: whether it began sending shares does not matter (a
    // robot's output needs every party's shares, so if any robot may retry, none has one).
    const int self = transport.self();
    const bool helper = self >= 0 && self < order.parties() && order.roles[self] == PeerRole::kHelper;
    rep.retryable = (helper || !outputs_begun) && LostOrStuck(s);
    if (s.abort_info()) rep.culprit_core = s.abort_info()->culprit;
    const int reporter = s.abort_info() ? s.abort_info()->reporter : -1;
    // What this daemon's own link to the culprit says, for its journal only (not the agreed
    // reason): only when this daemon reported the loss itself.
    if (rep.culprit_core >= 0 && rep.culprit_core != transport.self() &&
        reporter == transport.self()) {
      rep.culprit_link_error = link_error(rep.culprit_core);
    }
    rep.reason = FleetAbortReason(s, order);
    rep.duration_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  };
  progress.Reset();
  auto variants = FleetVariants(order, config, job);
  if (!variants.ok()) {
    rep.setup_failed = true;
    return fail(variants.status());
  }
  // Committee mode: a client exchanges proposals with the members only (its only links).
  const bool client = !order.member(transport.self());
  if (!client && AuctionParamsFor(config).algorithm == privauction::AuctionAlgorithm::kBertsekas) {
    const int computing = order.committee.empty() ? order.parties()
                                                  : static_cast<int>(order.committee.size());
    progress.rounds_per_iteration = variants->per_iteration.rounds;
    progress.bytes_per_iteration =
        variants->per_iteration.bytes_total / static_cast<uint64_t>(std::max(1, computing));
  }
  int setup_culprit = -1;
  Status s = net::AgreeOnSession(transport, FleetProposal(order, config, job, *variants),
                                 t0 + timeouts.setup, client ? order.committee : std::vector<int>{},
                                 &setup_culprit);
  if (!s.ok()) {
    // The others may have agreed among themselves and be waiting in the engine for this
    // party (a peer can send a good proposal to some and a bad one to others): tell them,
    // or they wait for the progress bound.
    transport.SendAbort(job.session,
                        privauction::EncodeAbort(privauction::AbortInfo{
                            job.session, 0, setup_culprit, s.code(), transport.self()}));
    rep.setup_failed = true;
    return fail(s);
  }
  progress.in_setup = false;
  const int parties = order.committee.empty() ? transport.parties()
                                              : static_cast<int>(order.committee.size());
  auto shamir = privauction::Shamir::Create(privauction::Field::Mersenne127(), parties,
                                            (parties - 1) / 2);
  if (!shamir.ok()) return fail(shamir.status());
  auto rng = privauction::Prg::FromSystem(config.prf);
  if (!rng.ok()) return fail(rng.status());
  rep.variants = privauction::VariantsText(variants->relay, variants->variants);
  if (client) {
    const std::string what = rep.variants;
    rep = RunAsClient(transport, order, config, timeouts, job, *shamir, *rng, set_up, test_cheat);
    rep.variants = what;
    if (!rep.status.ok()) return fail(rep.status);
    rep.duration_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  }
  privauction::EngineOptions eo;
  eo.session = job.session;
  eo.receive_timeout = timeouts.receive;
  eo.relay = variants->relay;
  eo.prf = config.prf;
  eo.security = config.security;
  eo.test_cheat = test_cheat;  // a test hook: only the test-only daemon binary sets one
  eo.committee = order.committee;
  privauction::Engine engine(*shamir, transport, *rng, eo);
  s = engine.Setup();
  privauction::AuctionOutcome outcome;
  if (s.ok()) {
    if (set_up) set_up();
    AuctionParams params = JobParams(config, job);
    params.variants = variants->variants;
    params.progress_iterations = &progress.iterations;
    auto out = privauction::RunAuction(engine, privauction::AuctionShape{order.robots, job.tasks},
                                       params, job.row);
    if (out.ok()) outcome = std::move(out).value();
    s = out.status();
  }
  if (s.ok()) s = engine.Finish();
  outputs_begun = engine.outputs_begun();
  const privauction::EngineStats stats = engine.stats();
  rep.rounds = stats.rounds;
  rep.bytes_sent = stats.bytes_sent;
  rep.prf_bytes = stats.prf_bytes;
  rep.prg_bytes = stats.prg_bytes;
  // A failed run's count is how far it got (the outcome is the finished run's).
  rep.iterations = s.ok() ? outcome.iterations : progress.iterations.load();
  rep.value_bits = outcome.value_bits;
  if (!s.ok()) return fail(s);
  rep.task = outcome.task;
  rep.duration_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace privauctiond
