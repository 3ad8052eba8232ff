#include "sim_party.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include <spdlog/sinks/stdout_sinks.h>

#include "privauction/auction.h"
#include "privauction/faulty_transport.h"
#include "privauction/random.h"
#include "privauction/shamir.h"
#include "privauction/testkit/pki.h"
#include "privauctiond/net/tls_identity.h"
#include "privauctiond/net/tls_transport.h"

namespace privauction::sim {

Status WriteTestFleet(const std::string& dir, const std::vector<std::string>& ids) {
  PA_ASSIGN_OR_RETURN(privauction::testkit::TestPki pki, privauction::testkit::TestPki::Create("privauction test fleet CA"));
  return pki.WriteFleet(dir, ids);
}

Result<nlohmann::json> RunParty(const PartyRunOptions& o) {
  PA_ASSIGN_OR_RETURN(AuctionParams params, PrepareParams(o.auction));
  const int n = static_cast<int>(o.auction.values.size());
  const int m = static_cast<int>(o.auction.values[0].size());
  const int parties = n + o.auction.helpers;
  if (o.heartbeat_ms >= o.dead_after_ms) {
    return Status::InvalidArgument("--heartbeat-ms (" + std::to_string(o.heartbeat_ms) +
                                   ") must be less than --dead-after-ms (" +
                                   std::to_string(o.dead_after_ms) + ")");
  }
  if (static_cast<int>(o.peers.size()) + 1 != parties) {
    return Status::InvalidArgument("the fleet has " + std::to_string(o.peers.size() + 1) +
                                   " parties, the auction needs " + std::to_string(parties));
  }
  privauctiond::net::TlsCredentials cred;
  PA_ASSIGN_OR_RETURN(cred.ca_pem, privauctiond::net::ReadTextFile(o.fleet_dir + "/ca.pem"));
  PA_ASSIGN_OR_RETURN(cred.cert_pem, privauctiond::net::ReadTextFile(o.fleet_dir + "/" + o.id + ".pem"));
  PA_ASSIGN_OR_RETURN(cred.key_pem, privauctiond::net::ReadTextFile(o.fleet_dir + "/" + o.id + ".key"));
  PA_ASSIGN_OR_RETURN(auto tls, privauctiond::net::MakeMeshTlsContext(cred));
  SecureWipe(cred.key_pem.data(), cred.key_pem.size());

  auto log = std::make_shared<spdlog::logger>(o.id, std::make_shared<spdlog::sinks::stderr_sink_mt>());
  log->set_level(spdlog::level::warn);
  privauctiond::net::MeshOptions mo;
  mo.self_id = o.id;
  mo.listen_port = o.listen_port;
  mo.peers = o.peers;
  mo.backoff_initial = std::chrono::milliseconds(20);
  mo.backoff_max = std::chrono::milliseconds(500);
  mo.timing.dead_after = std::chrono::milliseconds(o.dead_after_ms);
  mo.timing.heartbeat_interval = std::chrono::milliseconds(o.heartbeat_ms);
  privauctiond::net::IoThread io;
  PA_ASSIGN_OR_RETURN(auto mesh, privauctiond::net::PeerMesh::Create(io.io(), mo, tls, log));
  privauctiond::net::TlsTransport tls_transport(*mesh);
  tls_transport.SetProgressBound(std::chrono::milliseconds(o.progress_ms));
  FaultPlan stall;
  if (o.test_stall_at_step > 0) stall.stall_at_step = o.test_stall_at_step;
  FaultyTransport transport(tls_transport, stall);
  // On every way out, the mesh and its io thread stop before `transport` is destroyed.
  struct StopFirst {
    privauctiond::net::PeerMesh& mesh;
    privauctiond::net::IoThread& io;
    ~StopFirst() {
      mesh.Stop();
      io.Stop();
    }
  } stop_first{*mesh, io};
  nlohmann::json j;
  j["id"] = o.id;
  j["party"] = mesh->self_index();
  auto finish = [&](const Status& s) {
    j["status"] = s.ok() ? "ok" : StatusCodeName(s.code());
    if (s.abort_info()) {
      j["abort"] = {{"step", s.abort_info()->step},
                    {"culprit", s.abort_info()->culprit},
                    {"cause", StatusCodeName(s.abort_info()->cause)}};
    }
    if (!s.ok()) j["message"] = s.message();
    return j;
  };
  PA_RETURN_IF_ERROR(mesh->Listen());
  mesh->StartDialing();
  const auto t0 = std::chrono::steady_clock::now();
  if (!mesh->WaitAllUp(t0 + std::chrono::milliseconds(o.connect_timeout_ms))) {
    return finish(Status::DeadlineExceeded("not every peer link came up within " +
                                           std::to_string(o.connect_timeout_ms) + " ms"));
  }
  const uint64_t session = o.auction.seed;
  EngineOptions eo;
  eo.session = session;
  eo.randomness = o.auction.randomness;
  eo.prf = o.auction.prf;
  eo.receive_timeout = std::chrono::milliseconds(o.receive_timeout_ms);
  nlohmann::json variants;
  if (params.algorithm == AuctionAlgorithm::kBertsekas) {
    PA_RETURN_IF_ERROR(ResolveVariants(o.auction, parties,
                                       Engine::WouldUsePrss(eo, parties, (parties - 1) / 2),
                                       &params, &eo, &variants));
    j["variants"] = variants;
  }
  Result<privauctiond::net::SessionProposal> proposal =
      ProposalFor(o.auction, params, mesh->fleet(), n, m, session, eo.relay);
  if (!proposal.ok()) return finish(proposal.status());
  Status s = privauctiond::net::AgreeOnSession(
      tls_transport, *proposal, std::chrono::steady_clock::now() + std::chrono::seconds(20));
  if (!s.ok()) return finish(s);
  // For tests that must fault a party inside the auction, not before it (check_kill.py).
  std::fprintf(stderr, "%s: session set up, auction running\n", o.id.c_str());
  std::fflush(stderr);

  const Field& field = Field::Mersenne127();
  PA_ASSIGN_OR_RETURN(Shamir shamir, Shamir::Create(field, parties, (parties - 1) / 2));
  PA_ASSIGN_OR_RETURN(Prg rng, Prg::FromSystem(eo.prf));
  Engine engine(shamir, transport, rng, eo);
  s = engine.Setup();
  const int self = mesh->self_index();
  std::optional<int> task;
  int iterations = 0;
  if (s.ok()) {
    const std::vector<int64_t> row = self < n ? o.auction.values[self] : std::vector<int64_t>{};
    Result<AuctionOutcome> out = RunAuction(engine, AuctionShape{n, m}, params, row);
    if (out.ok()) {
      task = out->task;
      iterations = out->iterations;
    }
    s = out.status();
  }
  if (s.ok()) s = engine.Finish();
  if (s.ok()) {
    if (task) j["task"] = *task; else j["task"] = nullptr;
    j["iterations"] = iterations;
    j["rounds"] = engine.stats().rounds;
    j["bytes_sent"] = engine.stats().bytes_sent;
    j["prf_bytes"] = engine.stats().prf_bytes;
    j["prg_bytes"] = engine.stats().prg_bytes;
  }
  return finish(s);
}

}  // namespace privauction::sim
