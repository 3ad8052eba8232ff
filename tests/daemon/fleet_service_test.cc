// Tests of the fleet's AuctionService (fleet_service.h, doc/daemon.md "Auction lifecycle"): N
// services in one process, each with its own PeerMesh over real TLS on 127.0.0.1 with throwaway
// certificates. Results are checked against an independent exact optimum (Hungarian); every
// API error path; waiting, timeouts, withdrawal, queueing, a peer killed mid-auction and its
// restart. Instances are small (3x3 .. 5x5) and timeouts short.
#include "privauctiond/fleet_service.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <future>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../core/exact_solver.h"
#include "privauction/auction_plain.h"
#include "privauction/testkit/captured_log.h"
#include "privauction/testkit/pki.h"
#include "privauctiond/control_message.h"
#include "privauctiond/net/tls_identity.h"

namespace privauctiond {
namespace {

using Clock = std::chrono::steady_clock;
using State = AuctionResult::State;
using Values = std::vector<std::vector<int64_t>>;
using privauction::Bytes;
using privauction::testkit::CapturedLog;
using privauction::testkit::TestPki;

struct FleetOptions {
  int robots = 3;
  int helpers = 0;
  AuctionConfig auction;
  TimeoutConfig timeouts;
  ResultsConfig results;
  // Applied to node i's config (ids sorted) after the common settings, e.g. one odd [auction].
  std::function<void(size_t, DaemonConfig&)> tweak;
};

TimeoutConfig ShortTimeouts() {
  TimeoutConfig t;
  t.submit = std::chrono::seconds(60);
  t.receive = std::chrono::milliseconds(10000);
  t.dead_after = std::chrono::milliseconds(2000);
  t.heartbeat = std::chrono::milliseconds(250);
  t.handshake = std::chrono::milliseconds(5000);
  t.setup = std::chrono::milliseconds(10000);
  return t;
}

// N daemons' services in one process: robots "r00".., helpers "h00".. (so a helper, if any, is
// the coordinator: the least id). Node i can be killed (as a crashed process: links drop, no
// goodbye) and restarted (a new mesh and service under the same id and port).
class ServiceFleet {
 public:
  struct Node {
    DaemonConfig config;
    net::TlsCredentials credentials;
    uint16_t port = 0;
    std::unique_ptr<net::IoThread> io;
    std::unique_ptr<net::PeerMesh> mesh;
    std::unique_ptr<AuctionService> service;
  };

  explicit ServiceFleet(const FleetOptions& o) {
    auto pki = TestPki::Create("fleet service test CA");
    EXPECT_TRUE(pki.ok()) << pki.status().ToString();
    std::vector<std::pair<std::string, PeerRole>> ids;
    for (int i = 0; i < o.helpers; ++i) ids.emplace_back(Id("h", i), PeerRole::kHelper);
    for (int i = 0; i < o.robots; ++i) ids.emplace_back(Id("r", i), PeerRole::kRobot);
    std::sort(ids.begin(), ids.end());
    for (const auto& [id, role] : ids) {
      auto node = std::make_unique<Node>();
      auto cred = pki->Issue(id);
      EXPECT_TRUE(cred.ok()) << cred.status().ToString();
      node->credentials = net::TlsCredentials{pki->ca_cert_pem(), cred->cert_pem, cred->key_pem};
      node->config.self_id = id;
      node->config.role = role;
      node->config.listen_host = "127.0.0.1";
      node->config.auction = o.auction;
      node->config.timeouts = o.timeouts;
      node->config.results = o.results;
      for (const auto& [pid, prole] : ids) {
        if (pid != id) node->config.peers.push_back(PeerEntry{pid, prole, "127.0.0.1", 0});
      }
      if (o.tweak) o.tweak(nodes_.size(), node->config);
      nodes_.push_back(std::move(node));
    }
    for (size_t i = 0; i < nodes_.size(); ++i) StartNode(i);
    for (size_t i = 0; i < nodes_.size(); ++i) Dial(i);
    EXPECT_TRUE(WaitLinked()) << log.Dump();
  }

  ~ServiceFleet() {
    for (size_t i = 0; i < nodes_.size(); ++i) {
      if (nodes_[i]->service) nodes_[i]->service->Shutdown();
    }
    for (size_t i = 0; i < nodes_.size(); ++i) StopNode(i);
  }

  int size() const { return static_cast<int>(nodes_.size()); }
  const std::string& id(int i) const { return nodes_[i]->config.self_id; }
  bool robot(int i) const { return nodes_[i]->config.role == PeerRole::kRobot; }
  AuctionService& service(int i) { return *nodes_[i]->service; }
  net::PeerMesh& mesh(int i) { return *nodes_[i]->mesh; }
  int index_of(const std::string& id) const {
    for (int i = 0; i < size(); ++i) {
      if (this->id(i) == id) return i;
    }
    return -1;
  }
  std::vector<int> robots() const {
    std::vector<int> r;
    for (int i = 0; i < size(); ++i) {
      if (robot(i)) r.push_back(i);
    }
    return r;
  }

  // A crash: the listener and links close at once, the io thread stops; then the service
  // (whose worker may still wait on a receive) is shut down and everything is destroyed.
  void Kill(int i) {
    nodes_[i]->mesh->Stop();
    nodes_[i]->io->Stop();
    nodes_[i]->service->Shutdown();
    StopNode(i);
  }
  void Restart(int i) {
    StartNode(i);
    Dial(i);
  }

  bool WaitLinked(std::chrono::milliseconds within = std::chrono::milliseconds(20000)) {
    const auto until = Clock::now() + within;
    for (auto& n : nodes_) {
      if (n->mesh && !n->mesh->WaitAllUp(until)) return false;
    }
    return true;
  }

  CapturedLog log;

 private:
  static std::string Id(const char* prefix, int i) {
    char buf[16];
    std::snprintf(buf, sizeof(buf), "%s%02d", prefix, i);
    return buf;
  }

  void StartNode(size_t i) {
    Node& n = *nodes_[i];
    auto tls = net::MakeMeshTlsContext(n.credentials);
    ASSERT_TRUE(tls.ok()) << tls.status().ToString();
    net::MeshOptions mo;
    mo.self_id = n.config.self_id;
    mo.listen_host = "127.0.0.1";
    mo.listen_port = n.port;
    mo.backoff_initial = std::chrono::milliseconds(20);
    mo.backoff_max = std::chrono::milliseconds(300);
    mo.timing.dead_after = n.config.timeouts.dead_after;
    mo.timing.heartbeat_interval = n.config.timeouts.heartbeat;
    mo.timing.handshake_timeout = n.config.timeouts.handshake;
    for (const auto& p : n.config.peers) mo.peers.push_back(net::PeerAddress{p.id, p.host, 0});
    auto logger = std::make_shared<spdlog::logger>(n.config.self_id, log.sink);
    logger->set_level(spdlog::level::debug);
    n.io = std::make_unique<net::IoThread>();
    auto mesh = net::PeerMesh::Create(n.io->io(), mo, *tls, logger);
    ASSERT_TRUE(mesh.ok()) << mesh.status().ToString();
    n.mesh = std::move(mesh).value();
    n.service = MakeFleetService(n.io->io(), *n.mesh, n.config, logger);
    const privauction::Status s = n.mesh->Listen();
    ASSERT_TRUE(s.ok()) << s.ToString();
    n.port = n.mesh->listen_port();
  }

  void Dial(size_t i) {
    Node& n = *nodes_[i];
    for (const auto& other : nodes_) {
      if (other.get() != &n) n.mesh->SetPeerAddress(other->config.self_id, "127.0.0.1", other->port);
    }
    n.mesh->StartDialing();
  }

  void StopNode(size_t i) {
    Node& n = *nodes_[i];
    if (!n.mesh) return;
    n.mesh->Stop();
    n.io->Stop();
    n.service.reset();
    n.mesh.reset();
    n.io.reset();
  }

  std::vector<std::unique_ptr<Node>> nodes_;
};

// ------------------------------------------------------------------ helpers

const char* StateName(State s) {
  switch (s) {
    case State::kPending: return "pending";
    case State::kAssigned: return "assigned";
    case State::kUnassigned: return "unassigned";
    case State::kAborted: return "aborted";
    case State::kMissed: return "missed";
  }
  return "?";
}

std::optional<ApiErrorCode> Submit(AuctionService& s, const std::string& auction,
                                   std::vector<int64_t> values,
                                   std::vector<std::string> names = {},
                                   std::optional<int> value_bits = std::nullopt) {
  SubmitRequest r;
  r.auction = auction;
  r.values = std::move(values);
  r.task_names = std::move(names);
  r.value_bits = value_bits;
  r.client = ClientCredentials{1234, 1000, 1000};
  auto e = s.Submit(std::move(r));
  if (e) return e->code;
  return std::nullopt;
}

// Waits (bounded) until `auction` is no longer pending on `s`, through OnFinal.
AuctionResult WaitFinal(AuctionService& s, const std::string& auction,
                        std::chrono::seconds within = std::chrono::seconds(60)) {
  auto promise = std::make_shared<std::promise<AuctionResult>>();
  auto future = promise->get_future();
  const uint64_t h = s.OnFinal(auction, [promise](const AuctionResult& r) { promise->set_value(r); });
  if (h == 0) {
    AuctionResult unknown;
    unknown.state = State::kAborted;
    unknown.reason = "(test) unknown auction";
    return unknown;
  }
  if (future.wait_for(within) != std::future_status::ready) {
    s.CancelOnFinal(h);
    AuctionResult timeout;
    timeout.reason = "(test) still pending";
    return timeout;
  }
  return future.get();
}

template <typename Pred>
bool WaitUntil(Pred pred, std::chrono::milliseconds within = std::chrono::milliseconds(10000)) {
  const auto until = Clock::now() + within;
  while (!pred()) {
    if (Clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

Values RandomValues(uint64_t seed, int n, int m, int64_t lo = 1000, int64_t hi = 9000) {
  std::mt19937_64 g(seed);
  Values v(n, std::vector<int64_t>(m));
  for (auto& row : v) {
    for (auto& x : row) x = lo + static_cast<int64_t>(g() % static_cast<uint64_t>(hi - lo + 1));
  }
  return v;
}

privauction::i128 Optimum(const Values& v) {
  int M = 0;
  Values sq = privauction::PadToSquare(v, &M);
  std::vector<int> r2c;
  return privauction::testing_exact::HungarianMax(sq, &r2c);
}

// Submits row k of `v` on the k-th robot, waits for every robot's result, and checks that the
// assignment is an exact optimum (distinct tasks; unassigned only when n > m). Returns results.
std::vector<AuctionResult> RunAndCheck(ServiceFleet& f, const std::string& auction,
                                       const Values& v) {
  const std::vector<int> robots = f.robots();
  for (size_t k = 0; k < robots.size(); ++k) {
    EXPECT_EQ(Submit(f.service(robots[k]), auction, v[k]), std::nullopt) << f.id(robots[k]);
  }
  std::vector<AuctionResult> results;
  privauction::i128 total = 0;
  std::set<int> used;
  const int m = static_cast<int>(v[0].size());
  for (size_t k = 0; k < robots.size(); ++k) {
    AuctionResult r = WaitFinal(f.service(robots[k]), auction);
    EXPECT_TRUE(r.state == State::kAssigned || r.state == State::kUnassigned)
        << f.id(robots[k]) << ": " << StateName(r.state) << " " << r.reason;
    if (r.state == State::kAssigned) {
      EXPECT_TRUE(r.task && *r.task >= 0 && *r.task < m);
      if (r.task) {
        EXPECT_TRUE(used.insert(*r.task).second) << "task " << *r.task << " assigned twice";
        total += v[k][*r.task];
      }
    }
    results.push_back(r);
  }
  const int assigned = static_cast<int>(used.size());
  EXPECT_EQ(assigned, std::min<int>(m, static_cast<int>(robots.size())));
  EXPECT_TRUE(total == Optimum(v)) << "not an exact optimum";
  return results;
}

// No log line of the fleet contains any submitted value (values are 4-5 digit numbers here).
void ExpectNoValuesLogged(const ServiceFleet& f, const Values& v) {
  const std::string dump = f.log.Dump();
  for (const auto& row : v) {
    for (int64_t x : row) {
      EXPECT_EQ(dump.find(std::to_string(x)), std::string::npos) << "value logged: " << x;
    }
  }
}

// ------------------------------------------------------------------ tests

TEST(FleetServiceTest, ThreeRobotsEachGetTheirOwnOptimalTask) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  const Values v = RandomValues(1, 3, 3, 10000, 30000);
  auto changes = std::make_shared<std::atomic<int>>(0);
  f.service(1).SetChangeCallback([changes] { ++*changes; });
  const auto t0 = Clock::now();
  const auto results = RunAndCheck(f, "first-3x3", v);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  for (int i = 0; i < 3; ++i) EXPECT_EQ(results[i].state, State::kAssigned);
  for (int i = 0; i < f.size(); ++i) {
    const ServiceStatus st = f.service(i).Status();
    ASSERT_TRUE(st.last.has_value());
    EXPECT_EQ(st.last->id, "first-3x3");
    EXPECT_EQ(st.last->state, "finished");
    EXPECT_GT(st.last->rounds, 0u);
    EXPECT_GT(st.last->bytes_sent, 0u);
    EXPECT_GT(st.last->prf_bytes, 0u);  // 3 parties: PRSS and pairwise keys
    EXPECT_GT(st.last->prg_bytes, 0u);
    EXPECT_GT(st.last->iterations, 0);
    EXPECT_FALSE(st.running.has_value());
    EXPECT_EQ(st.peers.size(), 2u);
    for (const auto& p : st.peers) EXPECT_TRUE(p.link_up) << p.id;
    std::printf("[ figures ] %s: 3x3 over TLS, submit to last result %.0f ms; %d iterations, "
                "%llu rounds, %llu bytes sent, %.0f ms in the auction\n",
                f.id(i).c_str(), ms, st.last->iterations,
                static_cast<unsigned long long>(st.last->rounds),
                static_cast<unsigned long long>(st.last->bytes_sent), st.last->duration_ms);
  }
  EXPECT_GE(changes->load(), 3);  // submitted, running, finished at least
  EXPECT_TRUE(f.log.WaitFor({"first-3x3", "finished"}));
  ExpectNoValuesLogged(f, v);
}

TEST(FleetServiceTest, FourRobotsAndAHelper) {
  FleetOptions o;
  o.robots = 4;
  o.helpers = 1;
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  ASSERT_EQ(f.id(0), "h00");  // the helper sorts first: it is the coordinator
  const Values v = RandomValues(2, 4, 4);
  const auto results = RunAndCheck(f, "helped", v);
  for (const auto& r : results) EXPECT_EQ(r.state, State::kAssigned);
  // The helper took part and holds no task: it has no result to read.
  auto hr = f.service(0).Result("helped");
  ASSERT_TRUE(std::holds_alternative<ApiError>(hr));
  EXPECT_EQ(std::get<ApiError>(hr).code, ApiErrorCode::kNotARobot);
}

TEST(FleetServiceTest, MoreRobotsThanTasksLeavesSomeUnassigned) {
  FleetOptions o;
  o.robots = 4;
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  const Values v = RandomValues(3, 4, 2);
  const auto results = RunAndCheck(f, "few-tasks", v);
  int unassigned = 0;
  for (const auto& r : results) unassigned += r.state == State::kUnassigned ? 1 : 0;
  EXPECT_EQ(unassigned, 2);
}

TEST(FleetServiceTest, NamedTasksComeBackByName) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  const std::vector<std::string> names = {"ride-a", "ride-b", "ride-c"};
  const Values v = {{9, 1, 1}, {1, 9, 1}, {1, 1, 9}};
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(Submit(f.service(k), "named", v[k], names), std::nullopt);
  }
  for (int k = 0; k < 3; ++k) {
    const AuctionResult r = WaitFinal(f.service(k), "named");
    ASSERT_EQ(r.state, State::kAssigned) << r.reason;
    EXPECT_EQ(r.task, k);
    EXPECT_EQ(r.task_name, names[k]);
  }
}

TEST(FleetServiceTest, ARobotThatNeverSubmitsKeepsTheAuctionWaitingAndIsNamed) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  const Values v = RandomValues(4, 3, 3);
  EXPECT_EQ(Submit(f.service(0), "lazy", v[0]), std::nullopt);
  EXPECT_EQ(Submit(f.service(1), "lazy", v[1]), std::nullopt);
  // Every daemon (the lazy one too) names r02 as not ready.
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(WaitUntil([&] {
      const ServiceStatus st = f.service(i).Status();
      return st.waiting.size() == 1 && st.waiting[0].id == "lazy" &&
             st.waiting[0].not_ready == std::vector<std::string>{"r02"} && st.waiting[0].tasks == 3;
    })) << f.id(i);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int i = 0; i < 2; ++i) {
    auto r = f.service(i).Result("lazy");
    ASSERT_TRUE(std::holds_alternative<AuctionResult>(r));
    EXPECT_EQ(std::get<AuctionResult>(r).state, State::kPending);
  }
  EXPECT_FALSE(f.service(0).Status().running.has_value());
  // Once it submits, the auction runs.
  EXPECT_EQ(Submit(f.service(2), "lazy", v[2]), std::nullopt);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(WaitFinal(f.service(i), "lazy").state, State::kAssigned);
}

// [auction] prf = "aes" on every daemon (issue 24; the default is chacha20): the auction runs on
// AES-128 and the status counts its keystream.
TEST(FleetServiceTest, AnAesFleetGivesOptimalTasks) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  o.auction.prf = privauction::PrfKind::kAes128;
  ServiceFleet f(o);
  const Values v = RandomValues(24, 3, 4, 10000, 30000);
  RunAndCheck(f, "aes-3x4", v);
  for (int i = 0; i < f.size(); ++i) {
    const ServiceStatus st = f.service(i).Status();
    ASSERT_TRUE(st.last.has_value());
    EXPECT_EQ(st.last->state, "finished");
    EXPECT_GT(st.last->prf_bytes, 0u);
    EXPECT_GT(st.last->prg_bytes, 0u);
  }
  EXPECT_TRUE(f.log.WaitFor({"aes-3x4", "finished", "prf "}));
  ExpectNoValuesLogged(f, v);
}

// One daemon on aes among chacha20 ones: the session set-up refuses the auction, naming the
// parameter, on every robot (no engine ever runs with mixed ciphers).
TEST(FleetServiceTest, AMixedPrfFleetIsRefusedAtSetUpNamingThePrf) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  o.tweak = [](size_t i, DaemonConfig& c) {
    if (i == 2) c.auction.prf = privauction::PrfKind::kAes128;
  };
  ServiceFleet f(o);
  const Values v = RandomValues(25, 3, 3, 10000, 30000);
  const std::vector<int> robots = f.robots();
  for (size_t k = 0; k < robots.size(); ++k) {
    EXPECT_EQ(Submit(f.service(robots[k]), "mixed", v[k]), std::nullopt) << f.id(robots[k]);
  }
  for (int r : robots) {
    const AuctionResult res = WaitFinal(f.service(r), "mixed", std::chrono::seconds(30));
    EXPECT_EQ(res.state, State::kAborted) << f.id(r) << ": " << res.reason;
    EXPECT_NE(res.reason.find("param.prf"), std::string::npos) << f.id(r) << ": " << res.reason;
  }
  ExpectNoValuesLogged(f, v);
}

TEST(FleetServiceTest, SubmitTimeoutAbortsNamingTheRobotsNeverReady) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  o.timeouts.submit = std::chrono::seconds(1);
  ServiceFleet f(o);
  const auto t0 = Clock::now();
  EXPECT_EQ(Submit(f.service(1), "alone", {1, 2, 3}), std::nullopt);
  const AuctionResult r = WaitFinal(f.service(1), "alone", std::chrono::seconds(10));
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  ASSERT_EQ(r.state, State::kAborted);
  EXPECT_NE(r.reason.find("submit timeout"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("r00"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("r02"), std::string::npos) << r.reason;
  EXPECT_EQ(r.reason.find("r01"), std::string::npos) << r.reason;
  EXPECT_GE(ms, 900);
  // The id is final; the others forget the announcement.
  EXPECT_EQ(Submit(f.service(1), "alone", {1, 2, 3}), ApiErrorCode::kAuctionFinished);
  EXPECT_TRUE(WaitUntil([&] { return f.service(0).Status().waiting.empty(); }));
  std::printf("[ figures ] submit timeout 1 s: aborted after %.0f ms\n", ms);
}

TEST(FleetServiceTest, WithdrawBeforeStart) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  const Values v = RandomValues(5, 3, 3);
  EXPECT_EQ(Submit(f.service(2), "w", v[2]), std::nullopt);
  EXPECT_EQ(f.service(2).Withdraw("w"), std::nullopt);
  auto r = f.service(2).Result("w");
  ASSERT_TRUE(std::holds_alternative<ApiError>(r));
  EXPECT_EQ(std::get<ApiError>(r).code, ApiErrorCode::kUnknownAuction);
  EXPECT_EQ(f.service(2).Withdraw("w")->code, ApiErrorCode::kUnknownAuction);
  EXPECT_EQ(Submit(f.service(0), "w", v[0]), std::nullopt);
  EXPECT_EQ(Submit(f.service(1), "w", v[1]), std::nullopt);
  EXPECT_TRUE(WaitUntil([&] {
    const ServiceStatus st = f.service(0).Status();
    return st.waiting.size() == 1 && st.waiting[0].not_ready == std::vector<std::string>{"r02"};
  }));
  // Withdrawn ids are not final: it may submit again, and the auction runs.
  EXPECT_EQ(Submit(f.service(2), "w", v[2]), std::nullopt);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(WaitFinal(f.service(i), "w").state, State::kAssigned);
}

TEST(FleetServiceTest, EveryApiErrorPath) {
  FleetOptions o;
  o.robots = 3;
  o.helpers = 1;
  o.auction.value_bits = 8;
  o.auction.max_tasks = 4;
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  AuctionService& helper = f.service(0);
  AuctionService& a = f.service(1);
  AuctionService& b = f.service(2);
  AuctionService& c = f.service(3);
  EXPECT_EQ(Submit(a, "", {1}), ApiErrorCode::kBadAuctionId);
  EXPECT_EQ(Submit(a, std::string(65, 'x'), {1}), ApiErrorCode::kBadAuctionId);
  EXPECT_EQ(Submit(a, "a b", {1}), ApiErrorCode::kBadAuctionId);
  EXPECT_EQ(Submit(a, "ok", {}), ApiErrorCode::kWrongLength);
  EXPECT_EQ(Submit(a, "ok", {1, 2, 3, 4, 5}), ApiErrorCode::kWrongLength);
  EXPECT_EQ(Submit(a, "ok", {1, 2}, {"only-one"}), ApiErrorCode::kWrongLength);
  EXPECT_EQ(Submit(a, "ok", {1, 2}, {"x", ""}), ApiErrorCode::kBadRequest);
  EXPECT_EQ(Submit(a, "ok", {1, 128}), ApiErrorCode::kOutOfRange);
  EXPECT_EQ(Submit(a, "ok", {-129, 1}), ApiErrorCode::kOutOfRange);
  {
    SubmitRequest r;
    r.auction = "ok";
    r.values = {5, 127, 4242};
    const auto e = a.Submit(r);
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->code, ApiErrorCode::kOutOfRange);
    EXPECT_NE(e->message.find("value 3 of 3"), std::string::npos) << e->message;
    EXPECT_EQ(e->message.find("4242"), std::string::npos) << "the message echoes the value";
  }
  EXPECT_EQ(Submit(helper, "ok", {1, 2}), ApiErrorCode::kNotARobot);
  EXPECT_EQ(helper.Withdraw("ok")->code, ApiErrorCode::kNotARobot);
  EXPECT_EQ(a.Withdraw("nothing")->code, ApiErrorCode::kUnknownAuction);
  EXPECT_EQ(a.Withdraw("bad id")->code, ApiErrorCode::kBadAuctionId);
  EXPECT_EQ(std::get<ApiError>(a.Result("nothing")).code, ApiErrorCode::kUnknownAuction);
  EXPECT_EQ(std::get<ApiError>(a.Result("bad id!")).code, ApiErrorCode::kBadAuctionId);
  EXPECT_EQ(a.OnFinal("nothing", [](const AuctionResult&) {}), 0u);

  // Task lists: b must submit what a announced.
  EXPECT_EQ(Submit(a, "t", {1, 2, 3}, {"x", "y", "z"}), std::nullopt);
  EXPECT_EQ(Submit(a, "t", {1, 2, 3}, {"x", "y", "z"}), ApiErrorCode::kAlreadySubmitted);
  ASSERT_TRUE(WaitUntil([&] { return b.Status().waiting.size() == 1; }));
  EXPECT_EQ(Submit(b, "t", {1, 2}), ApiErrorCode::kTaskListMismatch);
  EXPECT_EQ(Submit(b, "t", {1, 2, 3}), ApiErrorCode::kTaskListMismatch);
  EXPECT_EQ(Submit(b, "t", {1, 2, 3}, {"x", "y", "w"}), ApiErrorCode::kTaskListMismatch);
  EXPECT_EQ(Submit(b, "t", {3, 1, 2}, {"x", "y", "z"}), std::nullopt);
  // While it runs, nothing can change it; after, the id is final.
  EXPECT_EQ(Submit(c, "t", {2, 3, 1}, {"x", "y", "z"}), std::nullopt);
  bool saw_running = false;
  WaitUntil([&] {
    if (!a.Status().running) return false;
    saw_running = true;
    auto w = a.Withdraw("t");
    EXPECT_TRUE(w.has_value());
    if (w && w->code == ApiErrorCode::kAuctionRunning) {
      EXPECT_EQ(Submit(a, "t", {1, 2, 3}, {"x", "y", "z"}), ApiErrorCode::kAuctionRunning);
    }
    return true;
  });
  EXPECT_TRUE(saw_running) << "never saw the auction running";
  EXPECT_EQ(WaitFinal(a, "t").state, State::kAssigned);
  EXPECT_EQ(Submit(a, "t", {1, 2, 3}, {"x", "y", "z"}), ApiErrorCode::kAuctionFinished);
  EXPECT_EQ(a.Withdraw("t")->code, ApiErrorCode::kAuctionFinished);
  EXPECT_EQ(WaitFinal(helper, "t").state, State::kUnassigned);

  // Busy: too many waiting submissions.
  int accepted = 0;
  std::optional<ApiErrorCode> last;
  for (int i = 0; i < 100 && !last; ++i) {
    last = Submit(c, "many-" + std::to_string(i), {1, 2});
    if (!last) ++accepted;
  }
  EXPECT_EQ(last, ApiErrorCode::kBusy);
  EXPECT_EQ(accepted, 64);

  // Shutting down: pending submissions end aborted "daemon stopping"; new work is refused.
  c.Shutdown();
  EXPECT_EQ(Submit(c, "late", {1, 2}), ApiErrorCode::kShuttingDown);
  EXPECT_EQ(c.Withdraw("many-0")->code, ApiErrorCode::kShuttingDown);
  const AuctionResult stopped = WaitFinal(c, "many-0", std::chrono::seconds(5));
  EXPECT_EQ(stopped.state, State::kAborted);
  EXPECT_EQ(stopped.reason, "daemon stopping");
}

// Issue 24: the value range is per auction, public, and agreed by the robots like the task list.
TEST(FleetServiceTest, PerAuctionValueBitsAgreedLikeTheTaskList) {
  FleetOptions o;
  o.robots = 3;
  o.helpers = 1;  // h00: the coordinator, told the range by the start
  o.auction.value_bits = 12;  // the ceiling
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  AuctionService& a = f.service(1);
  AuctionService& b = f.service(2);
  AuctionService& c = f.service(3);
  // Ranges outside 2..12, values outside the auction's range: out_of_range naming the range,
  // never the value.
  EXPECT_EQ(Submit(a, "r", {1, 2, 3}, {}, 13), ApiErrorCode::kOutOfRange);
  EXPECT_EQ(Submit(a, "r", {1, 2, 3}, {}, 1), ApiErrorCode::kOutOfRange);
  {
    SubmitRequest r;
    r.auction = "r";
    r.values = {5, 255, 256};
    r.value_bits = 9;
    const auto e = a.Submit(r);
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->code, ApiErrorCode::kOutOfRange);
    EXPECT_NE(e->message.find("value 3 of 3 is outside [-256, 256) (value_bits 9)"),
              std::string::npos) << e->message;
    r.value_bits = 13;
    const auto too_wide = a.Submit(r);
    ASSERT_TRUE(too_wide.has_value());
    EXPECT_NE(too_wide->message.find("value_bits 13 is outside 2..12"), std::string::npos)
        << too_wide->message;
  }
  EXPECT_EQ(Submit(a, "r", {-256, 255, 0}, {}, 9), std::nullopt);
  ASSERT_TRUE(WaitUntil([&] {
    const ServiceStatus st = b.Status();
    return st.waiting.size() == 1 && st.waiting[0].value_bits == 9;
  }));
  // b gives no range (derived, the fleet's default) or another one: refused naming a and both
  // ranges.
  for (std::optional<int> bits : {std::optional<int>(), std::optional<int>(10)}) {
    SubmitRequest r;
    r.auction = "r";
    r.values = {1, 2, 3};
    r.value_bits = bits;
    const auto e = b.Submit(r);
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->code, ApiErrorCode::kValueBitsMismatch);
    EXPECT_NE(e->message.find("robot r00 announced value_bits 9 for auction r, this submit " +
                              (bits ? std::to_string(*bits) : std::string("derived"))),
              std::string::npos)
        << e->message;
  }
  // Another task list is still a task-list mismatch, whatever the range.
  EXPECT_EQ(Submit(b, "r", {1, 2}, {}, 9), ApiErrorCode::kTaskListMismatch);
  EXPECT_EQ(Submit(b, "r", {200, -3, 7}, {}, 9), std::nullopt);
  EXPECT_EQ(Submit(c, "r", {0, 90, -200}, {}, 9), std::nullopt);
  for (int i = 1; i <= 3; ++i) EXPECT_EQ(WaitFinal(f.service(i), "r").state, State::kAssigned);
  EXPECT_EQ(WaitFinal(f.service(0), "r").state, State::kUnassigned);
  // Every party ran it with ell 9 (the proposal carries it; a mismatch would have refused it).
  EXPECT_TRUE(f.log.WaitFor({"auction r: submission accepted (3 tasks, value_bits 9"}));
  EXPECT_TRUE(f.log.WaitFor({"[h00]", "auction r: finished"})) << f.log.Dump();
}

// Issue 24: a submit without value_bits runs at the range the values need, derived on shares
// (the fleet's default, [auction] value_range = "derived"); every party, the helper too, ran it
// at that range and says so. With value_range = "ceiling" the same submits run at the ceiling.
TEST(FleetServiceTest, SubmitsWithoutValueBitsRunAtTheDerivedRange) {
  for (const ValueRange range : {ValueRange::kDerived, ValueRange::kCeiling}) {
    SCOPED_TRACE(range == ValueRange::kDerived ? "derived" : "ceiling");
    FleetOptions o;
    o.robots = 3;
    o.helpers = 1;
    o.auction.value_bits = 12;
    o.auction.value_range = range;
    o.timeouts = ShortTimeouts();
    ServiceFleet f(o);
    // Values in [-256, 256): 9 bits. The optimum is unique: r01 -> 0, r02 -> 1, r03 -> 2.
    EXPECT_EQ(Submit(f.service(1), "d", {200, -3, 7}), std::nullopt);
    ASSERT_TRUE(WaitUntil([&] { return f.service(2).Status().waiting.size() == 1; }));
    const ServiceStatus seen = f.service(2).Status();
    EXPECT_EQ(seen.waiting[0].value_bits, range == ValueRange::kDerived ? 0 : 12);
    EXPECT_EQ(Submit(f.service(2), "d", {0, 90, -200}), std::nullopt);
    EXPECT_EQ(Submit(f.service(3), "d", {5, 6, 100}), std::nullopt);
    for (int i = 1; i <= 3; ++i) {
      const AuctionResult r = WaitFinal(f.service(i), "d");
      ASSERT_EQ(r.state, State::kAssigned) << r.reason;
      EXPECT_EQ(r.task, i - 1);
    }
    EXPECT_EQ(WaitFinal(f.service(0), "d").state, State::kUnassigned);
    const int ran_at = range == ValueRange::kDerived ? 9 : 12;
    for (int i = 0; i <= 3; ++i) {
      ASSERT_TRUE(WaitUntil([&] { return f.service(i).Status().last.has_value(); }));
      EXPECT_EQ(f.service(i).Status().last->value_bits, ran_at) << i;
    }
    const std::string accepted = range == ValueRange::kDerived
                                     ? "auction d: submission accepted (3 tasks, value_bits derived"
                                     : "auction d: submission accepted (3 tasks, value_bits 12";
    EXPECT_TRUE(f.log.WaitFor({"[r01]", accepted})) << f.log.Dump();
    EXPECT_TRUE(f.log.WaitFor({"[h00]", "auction d: finished (", "iterations at value_bits " +
                               std::to_string(ran_at) +
                               (range == ValueRange::kDerived ? " (derived)" : ",")}))
        << f.log.Dump();
  }
}

// Robots that disagree on the range without seeing each other's submission first (both
// accepted) never start; the submit timeout names the robot and what it announced. A start
// whose range differs from this robot's submission is declined, naming both ranges.
TEST(FleetServiceTest, RobotsThatDisagreeOnValueBitsAreNamedAtTheTimeout) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  o.timeouts.submit = std::chrono::seconds(2);
  ServiceFleet f(o);
  auto control = [&](int from, const Bytes& payload) {
    return std::make_shared<const Bytes>(net::EncodeLinkFrame(
        net::LinkFrameType::kControl, 0, 0, static_cast<uint32_t>(from), payload.data(),
        payload.size()));
  };
  const std::string hash = FleetTaskListHash(3, {});
  EXPECT_EQ(Submit(f.service(1), "split", {1, 2, 3}, {}, 9), std::nullopt);
  ASSERT_TRUE(WaitUntil([&] { return f.service(0).Status().waiting.size() == 1; }));
  // The coordinator (r00) starts it with another range: r01 declines, naming both.
  EXPECT_TRUE(f.mesh(0).Send(1, control(0, EncodeControl(StartMessage{"split", 77, 3, 10,
                                                                      hash, 0, 0b111}))));
  EXPECT_TRUE(f.log.WaitFor({"[r01]", "declining the start of session",
                             "another value range (value_bits 10, here 9)"}))
      << f.log.Dump();
  // r02's announcement with the fleet's range (as if it had submitted before hearing r01's,
  // so both were accepted) reaches r01: r01's submit timeout names r02 and its range.
  EXPECT_TRUE(f.mesh(2).Send(1, control(2, EncodeControl(ReadyMessage{
                                               {ReadyEntry{"split", 3, 16, hash}}}))));
  const AuctionResult r = WaitFinal(f.service(1), "split", std::chrono::seconds(10));
  ASSERT_EQ(r.state, State::kAborted);
  EXPECT_NE(r.reason.find("robots never ready: r00, r02; r02 announced value_bits 16, this "
                          "robot 9"),
            std::string::npos)
      << r.reason;
}

TEST(FleetServiceTest, TwoAuctionsQueueAndFinishInIdOrder) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  std::mutex mu;
  std::vector<std::vector<std::string>> order(3);
  auto watch = [&](int i, const std::string& id) {
    f.service(i).OnFinal(id, [&, i, id](const AuctionResult&) {
      std::lock_guard<std::mutex> lock(mu);
      order[i].push_back(id);
    });
  };
  const Values v0 = RandomValues(6, 3, 4), va = RandomValues(7, 3, 3), vb = RandomValues(8, 3, 3);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(Submit(f.service(i), "x0", v0[i]), std::nullopt);
  for (int i = 0; i < 3; ++i) watch(i, "x0");
  // While x0 runs, "b" then "a" become ready everywhere: they queue, and start in id order.
  ASSERT_TRUE(WaitUntil([&] { return f.service(0).Status().running.has_value(); }));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(Submit(f.service(i), "b", vb[i]), std::nullopt);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(Submit(f.service(i), "a", va[i]), std::nullopt);
  for (int i = 0; i < 3; ++i) {
    watch(i, "a");
    watch(i, "b");
  }
  // r00's status shows both queued behind x0, in start order (once every robot's readiness has
  // reached it; x0 is still running then unless the machine is very slow).
  bool saw_queue = WaitUntil([&] {
    const ServiceStatus st = f.service(0).Status();
    if (!st.running || st.running->id != "x0") return true;
    return st.queued.size() == 2;
  });
  {
    const ServiceStatus st = f.service(0).Status();
    saw_queue = saw_queue && st.running && st.running->id == "x0";
    if (saw_queue) {
      ASSERT_EQ(st.queued.size(), 2u);
      EXPECT_EQ(st.queued[0].id, "a");
      EXPECT_EQ(st.queued[1].id, "b");
    }
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(WaitFinal(f.service(i), "b").state, State::kAssigned);
    EXPECT_EQ(WaitFinal(f.service(i), "a").state, State::kAssigned);
  }
  ASSERT_TRUE(WaitUntil([&] {
    std::lock_guard<std::mutex> lock(mu);
    return order[0].size() == 3 && order[1].size() == 3 && order[2].size() == 3;
  }));
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(order[i], (std::vector<std::string>{"x0", "a", "b"})) << f.id(i);
  }
  std::printf("[ note ] status showed both queued behind x0: %s\n", saw_queue ? "yes" : "no");
  if (std::getenv("FLEET_TEST_LOG")) std::printf("%s", f.log.Dump().c_str());
}

// Waits (up to a minute each) until the daemons `who` (indices into f) have set up `auction`'s
// session, so that a kill after it lands mid-auction, not in set-up.
bool AllSetUp(ServiceFleet& f, const std::string& auction, const std::vector<int>& who) {
  for (int i : who) {
    if (!f.log.WaitFor({"[" + f.id(i) + "]", "auction " + auction + ": session set up"}, 60000)) {
      return false;
    }
  }
  return true;
}

// Checks that the robots `who` (indices into f) got distinct tasks that are an exact optimum of
// their own rows (v[k] is robot k's row, by robot position).
void ExpectOptimalAmong(ServiceFleet& f, const std::string& auction, const Values& v,
                        const std::vector<int>& who, int attempts) {
  Values rows;
  privauction::i128 total = 0;
  std::set<int> used;
  for (int k : who) {
    const AuctionResult r = WaitFinal(f.service(f.robots()[k]), auction, std::chrono::seconds(60));
    EXPECT_TRUE(r.state == State::kAssigned || r.state == State::kUnassigned)
        << f.id(f.robots()[k]) << ": " << StateName(r.state) << " " << r.reason;
    EXPECT_EQ(r.attempts, attempts) << f.id(f.robots()[k]);
    EXPECT_EQ(r.participants.size(), who.size()) << f.id(f.robots()[k]);
    if (r.state == State::kAssigned && r.task) {
      EXPECT_TRUE(used.insert(*r.task).second) << "task " << *r.task << " assigned twice";
      total += v[k][*r.task];
    }
    rows.push_back(v[k]);
  }
  EXPECT_EQ(static_cast<int>(used.size()),
            std::min<int>(static_cast<int>(v[0].size()), static_cast<int>(who.size())));
  EXPECT_TRUE(total == Optimum(rows)) << "not an exact optimum over the participants' rows";
}

// A robot killed mid-auction, before any output: the survivors run the same id again among
// themselves (a fresh session), and every survivor reads one final optimal result over the
// survivors' rows; nobody reads aborted. The journal and the status show the attempt.
TEST(FleetServiceTest, APeerKilledMidAuctionIsRetriedAmongTheSurvivors) {
  FleetOptions o;
  o.robots = 4;
  o.timeouts = ShortTimeouts();
  o.auction.gather = std::chrono::milliseconds(500);
  ServiceFleet f(o);
  const int victim = f.index_of("r02");
  const Values v = RandomValues(9, 4, 5);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(Submit(f.service(i), "doomed", v[i]), std::nullopt);
  // Mid-auction: once every party has set up the session (on a slow run, e.g. under qemu, the
  // set-up alone takes longer than a fixed sleep, and a kill there is a set-up failure).
  ASSERT_TRUE(AllSetUp(f, "doomed", {0, 1, 2, 3})) << f.log.Dump();
  const auto t0 = Clock::now();
  f.Kill(victim);
  ExpectOptimalAmong(f, "doomed", v, {0, 1, 3}, 2);
  std::printf("[ figures ] survivors' results %.0f ms after the kill\n",
              std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  EXPECT_TRUE(f.log.WaitFor({"[r00]", "doomed: attempt 1: ", "r02", "runs again among the survivors"}))
      << f.log.Dump();
  EXPECT_TRUE(f.log.WaitFor({"[r00]", "doomed: finished (", "among 3 peers, t = 1, attempt 2"}))
      << f.log.Dump();
  const ServiceStatus st = f.service(0).Status();
  ASSERT_TRUE(st.last.has_value());
  EXPECT_EQ(st.last->state, "finished");
  EXPECT_EQ(st.last->attempts, 2);
  EXPECT_EQ(st.last->participants, (std::vector<std::string>{"r00", "r01", "r03"}));
  // The id is final everywhere that knows it.
  EXPECT_EQ(Submit(f.service(0), "doomed", v[0]), ApiErrorCode::kAuctionFinished);
  // The peer restarts (remembering nothing) and the next auction succeeds.
  f.Restart(victim);
  ASSERT_TRUE(f.WaitLinked()) << f.log.Dump();
  const Values w = RandomValues(10, 4, 4);
  RunAndCheck(f, "after", w);
}

// Robots that are off: after the gathering window the auction runs among the robots present
// (a quorum: 3 of 5), each result optimal over their rows, and the status named the absent
// ones while it gathered. A robot that comes back and submits the id it missed is told so.
TEST(FleetServiceTest, AbsentRobotsAreLeftOutAfterTheGatheringWindow) {
  FleetOptions o;
  o.robots = 5;
  o.timeouts = ShortTimeouts();
  o.auction.gather = std::chrono::milliseconds(1500);
  ServiceFleet f(o);
  f.Kill(f.index_of("r00"));  // the least id: the next one coordinates
  f.Kill(f.index_of("r03"));
  const Values v = RandomValues(21, 5, 6);
  const auto t0 = Clock::now();
  for (int k : {1, 2, 4}) EXPECT_EQ(Submit(f.service(k), "present", v[k]), std::nullopt);
  ASSERT_TRUE(WaitUntil([&] {
    const ServiceStatus st = f.service(1).Status();
    return !st.waiting.empty() && st.waiting[0].absent.size() == 2;
  })) << f.log.Dump();
  {
    const ServiceStatus st = f.service(1).Status();
    EXPECT_EQ(st.waiting[0].absent, (std::vector<std::string>{"r00", "r03"}));
    EXPECT_EQ(st.quorum, 3);
    EXPECT_EQ(st.registered_robots, 5);
  }
  ExpectOptimalAmong(f, "present", v, {1, 2, 4}, 1);
  const double waited = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_GE(waited, 1.4);  // the gathering window, at least
  EXPECT_TRUE(f.log.WaitFor({"[r01]", "present: starting it as session", "among r01, r02, r04"}))
      << f.log.Dump();
  EXPECT_TRUE(f.log.WaitFor({"[r02]", "present: started", "private against any 1 of the 3"}))
      << f.log.Dump();
  // r03 comes back: the id it missed is refused with the participants; a new id includes it.
  f.Restart(f.index_of("r03"));
  ASSERT_TRUE(WaitUntil([&] { return f.mesh(f.index_of("r03")).IsUp(f.index_of("r01")); }));
  // It hears of the start only if it was up then; it was not, so a fresh id is what it gets.
  const Values w = RandomValues(22, 5, 3);
  for (int k : {1, 2, 3, 4}) EXPECT_EQ(Submit(f.service(k), "back", w[k]), std::nullopt);
  ExpectOptimalAmong(f, "back", w, {1, 2, 3, 4}, 1);
}

// A loss that leaves fewer robots linked than the quorum: no retry, the survivors' result is
// final at once, naming the lost robot and the quorum.
TEST(FleetServiceTest, ALossBelowTheQuorumIsFinalAtOnce) {
  FleetOptions o;
  o.robots = 5;
  o.timeouts = ShortTimeouts();
  o.auction.gather = std::chrono::milliseconds(300);
  ServiceFleet f(o);
  f.Kill(f.index_of("r00"));
  f.Kill(f.index_of("r01"));
  const Values v = RandomValues(24, 5, 4);
  for (int k : {2, 3, 4}) EXPECT_EQ(Submit(f.service(k), "thin", v[k]), std::nullopt);
  ASSERT_TRUE(AllSetUp(f, "thin", {2, 3, 4})) << f.log.Dump();
  const auto t0 = Clock::now();
  f.Kill(f.index_of("r03"));
  for (int k : {2, 4}) {
    const AuctionResult r = WaitFinal(f.service(k), "thin", std::chrono::seconds(20));
    EXPECT_EQ(r.state, State::kAborted) << StateName(r.state);
    EXPECT_NE(r.reason.find("r03"), std::string::npos) << r.reason;
    EXPECT_NE(r.reason.find("not run again: below the quorum: 2 of 5 robots linked, quorum 3"),
              std::string::npos)
        << r.reason;
  }
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(10));
}

// Below the quorum (2 of 5 robots): the auction never starts; the status says why, and the
// submit timeout ends it naming the quorum.
TEST(FleetServiceTest, BelowTheQuorumTheSubmitTimeoutNamesIt) {
  FleetOptions o;
  o.robots = 5;
  o.timeouts = ShortTimeouts();
  o.timeouts.submit = std::chrono::seconds(3);
  o.auction.gather = std::chrono::milliseconds(300);
  ServiceFleet f(o);
  for (const char* id : {"r00", "r01", "r02"}) f.Kill(f.index_of(id));
  const Values v = RandomValues(23, 5, 3);
  for (int k : {3, 4}) EXPECT_EQ(Submit(f.service(k), "few", v[k]), std::nullopt);
  for (int k : {3, 4}) {
    const AuctionResult r = WaitFinal(f.service(k), "few", std::chrono::seconds(20));
    EXPECT_EQ(r.state, State::kAborted) << StateName(r.state);
    EXPECT_NE(r.reason.find("quorum 3 of 5 robots"), std::string::npos) << r.reason;
    EXPECT_NE(r.reason.find("robots never ready: r00, r01, r02"), std::string::npos) << r.reason;
  }
}

TEST(FleetServiceTest, ResultsAreKeptForKeepCountAndIdsStayFinal) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  o.results.keep_count = 1;
  ServiceFleet f(o);
  RunAndCheck(f, "k1", RandomValues(13, 3, 3));
  EXPECT_TRUE(std::holds_alternative<AuctionResult>(f.service(0).Result("k1")));
  RunAndCheck(f, "k2", RandomValues(14, 3, 3));
  // The older result is dropped at the next tick; its id stays final.
  EXPECT_TRUE(WaitUntil([&] {
    auto r = f.service(0).Result("k1");
    return std::holds_alternative<ApiError>(r) &&
           std::get<ApiError>(r).code == ApiErrorCode::kUnknownAuction;
  }));
  EXPECT_TRUE(std::holds_alternative<AuctionResult>(f.service(0).Result("k2")));
  EXPECT_EQ(Submit(f.service(0), "k1", {1, 2, 3}), ApiErrorCode::kAuctionFinished);
}

// Bad control frames from a peer: a malformed one closes that link as out of protocol (it comes
// back); a start below the quorum, or one that leaves out its sender, is ignored; a start of an
// auction nobody submitted is declined; the fleet keeps working.
TEST(FleetServiceTest, BadControlFramesCloseTheLinkAndChangeNothing) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  auto control = [&](int from, const Bytes& payload) {
    return std::make_shared<const Bytes>(net::EncodeLinkFrame(
        net::LinkFrameType::kControl, 0, 0, static_cast<uint32_t>(from), payload.data(),
        payload.size()));
  };
  EXPECT_TRUE(f.mesh(1).Send(0, control(1, Bytes{2, 1, 'x'})));  // a truncated start
  EXPECT_TRUE(f.log.WaitFor({"[r00]", "link down", "out of protocol: control message: truncated"}))
      << f.log.Dump();
  ASSERT_TRUE(f.WaitLinked());
  ASSERT_TRUE(WaitUntil([&] { return f.mesh(2).IsUp(1); }));
  const std::string hash(64, 'a');
  EXPECT_TRUE(f.mesh(2).Send(1, control(2, EncodeControl(StartMessage{
                                               "forged", 99, 3, 16, hash, 0, 0b100}))));
  EXPECT_TRUE(f.log.WaitFor({"[r01]", "peer r02: sent a start for auction forged",
                             "1 robots take part, below the quorum of 2"}))
      << f.log.Dump();
  EXPECT_TRUE(f.mesh(2).Send(1, control(2, EncodeControl(StartMessage{
                                               "forged", 98, 3, 16, hash, 0, 0b011}))));
  EXPECT_TRUE(f.log.WaitFor({"[r01]", "forged", "it leaves out its sender"})) << f.log.Dump();
  EXPECT_TRUE(f.mesh(2).Send(1, control(2, EncodeControl(StartMessage{
                                               "forged", 97, 3, 16, hash, 0, 0b111}))));
  EXPECT_TRUE(f.log.WaitFor({"[r01]", "forged: declining the start of session", "no submission"}))
      << f.log.Dump();
  EXPECT_TRUE(std::holds_alternative<ApiError>(f.service(1).Result("forged")));
  RunAndCheck(f, "still-fine", RandomValues(15, 3, 3));
}

// Three robots, one stops mid-auction: its own clients read "daemon stopping"; the other two
// cannot run it again (3 computing peers are needed) and their submit timeout ends it, naming
// the attempt that r01 ended.
TEST(FleetServiceTest, ShutdownMidAuctionTellsItsClientsAndThePeers) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  o.timeouts.submit = std::chrono::seconds(4);
  ServiceFleet f(o);
  const Values v = RandomValues(11, 3, 4);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(Submit(f.service(i), "stop", v[i]), std::nullopt);
  ASSERT_TRUE(WaitUntil([&] { return f.service(1).Status().running.has_value(); }));
  const auto t0 = Clock::now();
  f.service(1).Shutdown();
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  const AuctionResult own = WaitFinal(f.service(1), "stop", std::chrono::seconds(1));
  EXPECT_EQ(own.state, State::kAborted);
  EXPECT_EQ(own.reason, "daemon stopping");
  for (int i : {0, 2}) {
    const AuctionResult r = WaitFinal(f.service(i), "stop", std::chrono::seconds(30));
    EXPECT_EQ(r.state, State::kAborted) << StateName(r.state);
    EXPECT_NE(r.reason.find("r01"), std::string::npos) << r.reason;
  }
  std::printf("[ figures ] Shutdown() with an auction running returned after %.0f ms\n", ms);
}

// A withdraw racing the coordinator's start: either it wins (the start is declined, every daemon
// goes back to waiting, and nothing is final) or it loses with auction_running (the auction
// runs). Both are consistent on every daemon.
TEST(FleetServiceTest, AWithdrawRacingTheStartIsConsistentEverywhere) {
  FleetOptions o;
  o.timeouts = ShortTimeouts();
  ServiceFleet f(o);
  const Values v = RandomValues(12, 3, 3);
  EXPECT_EQ(Submit(f.service(2), "race", v[2]), std::nullopt);
  EXPECT_EQ(Submit(f.service(1), "race", v[1]), std::nullopt);
  ASSERT_TRUE(WaitUntil([&] {
    const ServiceStatus st = f.service(0).Status();
    return st.waiting.size() == 1 && st.waiting[0].not_ready == std::vector<std::string>{"r00"};
  }));
  // r00 is the coordinator: its submit starts the auction at once, while r02 withdraws.
  std::atomic<bool> go{false};
  std::optional<ApiError> w;
  std::thread withdrawer([&] {
    while (!go) std::this_thread::yield();
    w = f.service(2).Withdraw("race");
  });
  go = true;
  EXPECT_EQ(Submit(f.service(0), "race", v[0]), std::nullopt);
  withdrawer.join();
  if (w) {
    EXPECT_EQ(w->code, ApiErrorCode::kAuctionRunning);
    std::printf("[ note ] the withdraw lost the race (auction_running)\n");
    for (int i = 0; i < 3; ++i) EXPECT_EQ(WaitFinal(f.service(i), "race").state, State::kAssigned);
    return;
  }
  std::printf("[ note ] the withdraw won the race; %s\n",
              f.log.Dump().find("declining the start") != std::string::npos
                  ? "the start was declined"
                  : "the coordinator knew before it could start");
  for (int i = 0; i < 2; ++i) {
    EXPECT_TRUE(WaitUntil([&] {
      const ServiceStatus st = f.service(i).Status();
      return !st.running && st.queued.empty() && st.waiting.size() == 1 &&
             st.waiting[0].not_ready == std::vector<std::string>{"r02"};
    })) << f.id(i);
    auto r = f.service(i).Result("race");
    ASSERT_TRUE(std::holds_alternative<AuctionResult>(r));
    EXPECT_EQ(std::get<AuctionResult>(r).state, State::kPending);
  }
  EXPECT_EQ(Submit(f.service(2), "race", v[2]), std::nullopt);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(WaitFinal(f.service(i), "race").state, State::kAssigned);
}

}  // namespace
}  // namespace privauctiond
