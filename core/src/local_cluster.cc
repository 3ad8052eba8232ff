#include "privauction/local_cluster.h"

#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "privauction/committee.h"
#include "privauction/in_memory_transport.h"
#include "privauction/random.h"
#include "privauction/shamir.h"

namespace privauction {

namespace {

EngineStats Delta(const EngineStats& a, const EngineStats& b) {
  return EngineStats{a.rounds - b.rounds,
                     a.messages_sent - b.messages_sent,
                     a.bytes_sent - b.bytes_sent,
                     a.messages_received - b.messages_received,
                     a.bytes_received - b.bytes_received,
                     a.random_elements - b.random_elements,
                     a.prf_bytes - b.prf_bytes,
                     a.prg_bytes - b.prg_bytes};
}

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void RunClient(const Shamir& shamir, const ClusterOptions& options, Transport& tr, Prg& rng,
               const ClientBody& body, const PartyHook& before_setup, PartyOutcome& out) {
  const auto t0 = std::chrono::steady_clock::now();
  out.client = true;
  if (before_setup) {
    out.status = before_setup(tr.self(), tr);
    if (!out.status.ok()) return;
  }
  ClientOptions co;
  co.session = options.engine.session;
  co.output_timeout = options.client_output_timeout;
  co.abort_grace = options.engine.abort_grace;
  co.security = options.engine.security;
  if (tr.self() == options.test_hooks.cheat_party) co.test_cheat = options.test_hooks.cheat;
  CommitteeClient client(shamir, tr, rng, options.committee, co);
  out.status = body(client);
  out.total_stats = out.op_stats = client.stats();
  out.total_ms = out.op_ms = MsSince(t0);
}

}  // namespace

void PartyContext::BeginOp() {
  start_ = engine_.stats();
  t0_ = std::chrono::steady_clock::now();
}

void PartyContext::EndOp() {
  op_ms = MsSince(t0_);
  op_stats = Delta(engine_.stats(), start_);
}

Result<std::vector<PartyOutcome>> RunLocalCluster(const Field& field, const ClusterOptions& options,
                                                  const PartyBody& body,
                                                  const ClientBody& client_body) {
  if (options.parties < 1) return Status::InvalidArgument("a cluster needs at least one party");
  InMemoryNetwork net(options.parties);
  std::vector<Transport*> transports;
  for (int i = 0; i < options.parties; ++i) transports.push_back(&net.endpoint(i));
  return RunParties(field, options, transports, body, nullptr, client_body);
}

Result<std::vector<PartyOutcome>> RunParties(const Field& field, const ClusterOptions& options,
                                             const std::vector<Transport*>& transports,
                                             const PartyBody& body, const PartyHook& before_setup,
                                             const ClientBody& client_body) {
  const int n = options.parties;
  if (static_cast<int>(transports.size()) != n) {
    return Status::InvalidArgument("one transport per party is needed");
  }
  for (int i = 0; i < n; ++i) {
    if (transports[i] == nullptr || transports[i]->self() != i || transports[i]->parties() != n) {
      return Status::InvalidArgument("transport " + std::to_string(i) + " is not party " +
                                     std::to_string(i) + " of " + std::to_string(n));
    }
  }
  if (before_setup && options.test_hooks.allow_t0) {
    return Status::InvalidArgument(
        "test hook allow_t0 is set: a session with a set-up never runs with t = 0");
  }
  if (before_setup && options.test_hooks.cheat_party >= 0) {
    return Status::InvalidArgument("test hook cheat_party is set: a session with a set-up has no "
                                   "cheating party");
  }
  const bool committee_mode = !options.committee.empty();
  if (committee_mode) {
    PA_RETURN_IF_ERROR(CheckCommittee(options.committee, n));
    if (!client_body && static_cast<int>(options.committee.size()) < n) {
      return Status::InvalidArgument("committee mode needs a client body");
    }
  }
  const int C = committee_mode ? static_cast<int>(options.committee.size()) : n;
  const int t = options.threshold >= 0 ? options.threshold : (C - 1) / 2;
  PA_ASSIGN_OR_RETURN(Shamir shamir, Shamir::Create(field, C, t, options.test_hooks.allow_t0));
  std::vector<bool> is_member(n, !committee_mode);
  for (int k : options.committee) is_member[k] = true;
  if (!options.faults.empty() && static_cast<int>(options.faults.size()) != n) {
    return Status::InvalidArgument("fault plans must be given for every party or none");
  }
  std::vector<Prg> rngs;
  for (int i = 0; i < n; ++i) {
    if (options.system_randomness) {
      PA_ASSIGN_OR_RETURN(Prg g, Prg::FromSystem(options.engine.prf));
      rngs.push_back(std::move(g));
    } else {
      rngs.push_back(Prg::FromSeed(options.seed, static_cast<uint64_t>(i), options.engine.prf));
    }
  }
  std::vector<std::unique_ptr<FaultyTransport>> faulty(n);
  std::vector<PartyOutcome> outcomes(n);
  std::vector<std::thread> threads;
  for (int i = 0; i < n; ++i) {
    Transport* tr = transports[i];
    if (!options.faults.empty()) {
      faulty[i] = std::make_unique<FaultyTransport>(*tr, options.faults[i], &field);
      tr = faulty[i].get();
    }
    if (!is_member[i]) {
      threads.emplace_back([&, i, tr] {
        RunClient(shamir, options, *tr, rngs[i], client_body, before_setup, outcomes[i]);
      });
      continue;
    }
    threads.emplace_back([&, i, tr] {
      const auto t0 = std::chrono::steady_clock::now();
      EngineOptions eo = options.engine;
      eo.committee = options.committee;
      eo.test_cheat = i == options.test_hooks.cheat_party ? options.test_hooks.cheat : TestCheat{};
      Engine engine(shamir, *tr, rngs[i], eo);
      PartyOutcome& out = outcomes[i];
      PartyContext ctx(engine);
      Status s = before_setup ? before_setup(i, *tr) : Status::Ok();
      if (s.ok()) s = engine.Setup();
      if (s.ok()) s = body(ctx);
      if (s.ok()) s = engine.Finish();
      out.status = s;
      out.op_stats = ctx.op_stats;
      out.op_ms = ctx.op_ms;
      out.total_stats = engine.stats();
      out.total_ms = MsSince(t0);
      out.reveals = engine.reveals();
      out.phases = engine.PhaseCosts();
      out.uses_prss = engine.uses_prss();
    });
  }
  for (auto& th : threads) th.join();
  return outcomes;
}

}  // namespace privauction
