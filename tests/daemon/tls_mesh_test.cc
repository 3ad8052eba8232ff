// The TLS peer mesh on loopback: auctions over real TLS equal the in-memory runs; outside
// peers with the wrong credentials or protocol are refused and logged; malformed and
// out-of-protocol frames close only their link; a killed or silent party ends the auction on
// every other party with the same abort; session set-up names the field that differs.
#include <poll.h>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <random>
#include <thread>

#include <boost/asio/connect.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>
#include <openssl/ssl.h>

#include "privauction/testkit/captured_log.h"
#include "privauction/auction.h"
#include "privauction/auction_plain.h"
#include "privauction/local_cluster.h"
#include "privauction/wire.h"
#include "privauction/testkit/loopback_fleet.h"
#include "privauctiond/net/session_setup.h"
#include "sim_auction.h"

namespace privauctiond::net {
namespace {

using namespace privauction::testkit;  // throwaway PKI, relays, log capture

namespace asio = boost::asio;
namespace ssl = boost::asio::ssl;
using asio::ip::tcp;
using privauction::Status;
using privauction::StatusCode;

std::unique_ptr<LoopbackFleet> StartFleet(int parties, CapturedLog* log = nullptr,
                                          std::optional<RelayOptions> relay = std::nullopt) {
  LoopbackFleetOptions o;
  o.parties = parties;
  o.relay = relay;
  o.timing.heartbeat_interval = std::chrono::milliseconds(200);
  o.timing.dead_after = std::chrono::milliseconds(1500);
  if (log != nullptr) o.log = log->logger;
  auto fleet = LoopbackFleet::Start(o);
  EXPECT_TRUE(fleet.ok()) << fleet.status().ToString();
  return fleet.ok() ? std::move(fleet).value() : nullptr;
}

// ---------------------------------------------------------------- auctions over TLS

std::vector<std::vector<int64_t>> RandomValues(int n, int m, uint64_t seed) {
  std::mt19937_64 g(seed);
  std::uniform_int_distribution<int64_t> d(-1000, 1000);
  std::vector<std::vector<int64_t>> v(n, std::vector<int64_t>(m));
  for (auto& row : v) {
    for (auto& x : row) x = d(g);
  }
  v[1] = v[0];  // identical rows: a tie the auction must break the same way on both transports
  return v;
}

struct TlsCase {
  int robots;
  int helpers;
};

class AuctionOverTls : public ::testing::TestWithParam<TlsCase> {};

// Two seeds per shape; one where PRIVAUCTION_AUCTION_SCALE is below 1 (scripts/test-cross
// under qemu, where one 7-party auction over TLS takes half a minute).
uint64_t TlsSeeds() {
  const char* env = std::getenv("PRIVAUCTION_AUCTION_SCALE");
  return env != nullptr && std::atof(env) < 1 ? 1 : 2;
}

TEST_P(AuctionOverTls, EqualsInMemory) {
  const TlsCase c = GetParam();
  for (uint64_t seed = 1; seed <= TlsSeeds(); ++seed) {
    privauction::sim::AuctionRunOptions o;
    o.values = RandomValues(c.robots, c.robots, seed * 31 + c.robots);
    o.helpers = c.helpers;
    o.seed = seed;
    auto memory = privauction::sim::RunAuctionSim(o);
    ASSERT_TRUE(memory.ok()) << memory.status().ToString();
    o.transport = "tls";
    auto tls = privauction::sim::RunAuctionSim(o);
    ASSERT_TRUE(tls.ok()) << tls.status().ToString();
    EXPECT_EQ((*tls)["assignment"], (*memory)["assignment"]);
    EXPECT_EQ((*tls)["iterations"], (*memory)["iterations"]);
    EXPECT_EQ((*tls)["rounds"], (*memory)["rounds"]);
    EXPECT_EQ((*tls)["bytes_per_party"], (*memory)["bytes_per_party"]);
    EXPECT_EQ((*tls)["revealed"], (*memory)["revealed"]);
    EXPECT_TRUE((*tls)["reference_match"].get<bool>());
    const int parties = c.robots + c.helpers;
    EXPECT_EQ((*tls)["tls"]["links"].get<int>(), parties * (parties - 1) / 2);
    // Framing and the set-up add a little to the engine's payload bytes, never less.
    EXPECT_GE((*tls)["tls"]["link_bytes_per_party"].get<uint64_t>(),
              (*tls)["bytes_per_party"].get<uint64_t>());
  }
}

INSTANTIATE_TEST_SUITE_P(N, AuctionOverTls,
                         ::testing::Values(TlsCase{3, 0}, TlsCase{5, 0}, TlsCase{4, 3}),
                         [](const auto& info) {
                           return "N" + std::to_string(info.param.robots + info.param.helpers);
                         });

TEST(AuctionOverTls, WithDelayingRelaysEqualsInMemory) {
  privauction::sim::AuctionRunOptions o;
  o.values = RandomValues(3, 3, 7);
  auto memory = privauction::sim::RunAuctionSim(o);
  ASSERT_TRUE(memory.ok());
  o.transport = "tls";
  o.delay_ms = 2;
  o.jitter_ms = 1;
  auto tls = privauction::sim::RunAuctionSim(o);
  ASSERT_TRUE(tls.ok()) << tls.status().ToString();
  EXPECT_EQ((*tls)["assignment"], (*memory)["assignment"]);
  EXPECT_EQ((*tls)["rounds"], (*memory)["rounds"]);
  // Every round waits for at least one relay pass each way.
  EXPECT_GE((*tls)["wall_ms"].get<double>(), (*tls)["rounds"].get<double>() * 2.0);
}

// ---------------------------------------------------------------- session set-up

TEST(SessionSetup, DisagreementNamesTheField) {
  auto fleet = StartFleet(3);
  ASSERT_NE(fleet, nullptr);
  SessionProposal base;
  base.session_id = 9;
  base.parties = fleet->ids();
  base.params = {{"algorithm", "bertsekas"}, {"ell", "16"}, {"kappa", "40"}};
  base.task_hash = TaskListHash("tasks:3");
  std::vector<Status> results(3);
  std::vector<std::thread> threads;
  for (int i = 0; i < 3; ++i) {
    threads.emplace_back([&, i] {
      SessionProposal mine = base;
      if (i == 2) mine.params[1].second = "32";
      results[i] = AgreeOnSession(fleet->transport(i), mine,
                                  std::chrono::steady_clock::now() + std::chrono::seconds(10));
    });
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(results[i].code(), StatusCode::kFailedPrecondition) << results[i].ToString();
    EXPECT_NE(results[i].message().find("'param.ell'"), std::string::npos) << results[i].message();
  }
  EXPECT_NE(results[0].message().find("party 2 (p02)"), std::string::npos);
  EXPECT_NE(results[2].message().find("party 0 (p00)"), std::string::npos);

  // The same fleet then agrees on a matching proposal (stale proposals do not get in the way).
  for (int i = 0; i < 3; ++i) {
    threads[i] = std::thread([&, i] {
      results[i] = AgreeOnSession(fleet->transport(i), base,
                                  std::chrono::steady_clock::now() + std::chrono::seconds(10));
    });
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(results[i].ok()) << results[i].ToString();
}

TEST(SessionSetup, DifferentSessionIdOrTasksAreNamed) {
  auto fleet = StartFleet(2);
  ASSERT_NE(fleet, nullptr);
  for (const std::string field : {"session", "tasks"}) {
    SessionProposal a;
    a.session_id = 5;
    a.parties = fleet->ids();
    a.task_hash = TaskListHash("tasks:4");
    SessionProposal b = a;
    if (field == "session") b.session_id = 6;
    else b.task_hash = TaskListHash("tasks:5");
    Status sa, sb;
    std::thread t([&] {
      sb = AgreeOnSession(fleet->transport(1), b,
                          std::chrono::steady_clock::now() + std::chrono::seconds(10));
    });
    sa = AgreeOnSession(fleet->transport(0), a,
                        std::chrono::steady_clock::now() + std::chrono::seconds(10));
    t.join();
    EXPECT_NE(sa.message().find("field '" + field + "'"), std::string::npos) << sa.message();
    EXPECT_NE(sb.message().find("field '" + field + "'"), std::string::npos) << sb.message();
  }
}

TEST(SessionSetup, TestHooksAreRefused) {
  privauction::AuctionParams params;
  EXPECT_TRUE(RefuseTestHooks(params).ok());
  for (int hook = 0; hook < 3; ++hook) {
    privauction::AuctionParams p;
    if (hook == 0) p.test_hooks.reveal_perturbation = true;
    if (hook == 1) p.test_hooks.noise_sink = [](const std::vector<std::vector<int64_t>>&) {};
    if (hook == 2) p.test_hooks.allow_small_kappa = true;
    const Status s = RefuseTestHooks(p);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << hook;
    EXPECT_NE(s.message().find("test hook"), std::string::npos) << s.message();
    // The simulator builds its proposals through the same check.
    privauction::sim::AuctionRunOptions o;
    auto proposal = privauction::sim::ProposalFor(o, p, {"p00", "p01", "p02"}, 3, 3, 1,
                                                  privauction::Relay::kAllToAll);
    EXPECT_EQ(proposal.status().code(), StatusCode::kInvalidArgument) << hook;
  }
  auto fleet = StartFleet(3);
  ASSERT_NE(fleet, nullptr);
  SessionProposal base;
  base.session_id = 4;
  base.parties = fleet->ids();
  base.params = {{"algorithm", "bertsekas"}};
  base.task_hash = TaskListHash("tasks:3");
  SessionProposal hooked = base;
  hooked.params.emplace_back("test_hooks.reveal_perturbation", "1");
  // Ours: refused before anything is sent.
  const Status ours = AgreeOnSession(fleet->transport(0), hooked,
                                     std::chrono::steady_clock::now() + std::chrono::seconds(5));
  EXPECT_EQ(ours.code(), StatusCode::kInvalidArgument) << ours.ToString();
  EXPECT_NE(ours.message().find("reserved for test hooks"), std::string::npos) << ours.message();
  // A peer's (party 1 sends one bypassing AgreeOnSession): refused, naming the peer.
  ASSERT_TRUE(fleet->transport(1).Send(0, 0, kSetupStep, EncodeProposal(hooked)).ok());
  const Status theirs = AgreeOnSession(fleet->transport(0), base,
                                       std::chrono::steady_clock::now() + std::chrono::seconds(5));
  EXPECT_EQ(theirs.code(), StatusCode::kFailedPrecondition) << theirs.ToString();
  EXPECT_NE(theirs.message().find("party 1 (p01) proposes parameter 'test_hooks."),
            std::string::npos)
      << theirs.message();
}

// ---------------------------------------------------------------- outside peers

// A TLS client that is not part of the fleet (or pretends to be).
class OutsidePeer {
 public:
  struct Options {
    std::optional<TlsCredentials> credentials;  // none: no client certificate
    bool tls12 = false;
  };

  explicit OutsidePeer(const Options& o) : ctx_(ssl::context::tls) {
    ctx_.set_verify_mode(ssl::verify_none);
    if (o.tls12) {
      SSL_CTX_set_min_proto_version(ctx_.native_handle(), TLS1_2_VERSION);
      SSL_CTX_set_max_proto_version(ctx_.native_handle(), TLS1_2_VERSION);
    }
    if (o.credentials) {
      ctx_.use_certificate_chain(asio::buffer(o.credentials->cert_pem));
      ctx_.use_private_key(asio::buffer(o.credentials->key_pem), ssl::context::pem);
    }
    stream_ = std::make_unique<ssl::stream<tcp::socket>>(io_, ctx_);
  }

  // Connects and handshakes; returns the handshake's error (TLS 1.3 rejections often show only
  // on the first read).
  boost::system::error_code Connect(uint16_t port, const char* source = nullptr) {
    boost::system::error_code ec;
    if (source != nullptr) {
      stream_->lowest_layer().open(tcp::v4(), ec);
      if (!ec) stream_->lowest_layer().bind(tcp::endpoint(asio::ip::make_address(source), 0), ec);
      if (ec) return ec;
    }
    stream_->lowest_layer().connect(tcp::endpoint(asio::ip::address_v4::loopback(), port), ec);
    if (ec) return ec;
    SetTimeout(5);
    stream_->handshake(ssl::stream_base::client, ec);
    return ec;
  }

  void SetTimeout(int seconds) {
    timeval tv{seconds, 0};
    setsockopt(stream_->lowest_layer().native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  }

  boost::system::error_code Write(const Bytes& bytes) {
    boost::system::error_code ec;
    asio::write(*stream_, asio::buffer(bytes), ec);
    return ec;
  }

  // Reads until the server closes or the read times out; true if the server closed (any
  // error other than a timeout) without ever sending a hello frame. Bounded by time, not by a
  // count of reads: frames the server sent while the test was busy writing (a heartbeat every
  // 200 ms, one TLS record each, hundreds of them while a slow run, e.g. under qemu, writes the
  // 300 MiB flood) come first.
  bool ClosedWithoutHello() {
    FrameDecoder d;
    std::array<uint8_t, 4096> buf;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (std::chrono::steady_clock::now() < until) {
      boost::system::error_code ec;
      const size_t n = stream_->read_some(asio::buffer(buf), ec);
      if (ec) {
        return ec != asio::error::would_block && ec != asio::error::try_again &&
               ec != asio::error::timed_out;
      }
      if (!d.Feed(buf.data(), n).ok()) return false;
      if (auto f = d.Next(); f && f->type == LinkFrameType::kHello) return false;
    }
    return false;
  }

  // True if the server closes the connection within `ms` (what arrives before the close is read
  // and ignored). Polls: a blocking read with SO_RCVTIMEO does not time out under asio.
  bool ClosesWithin(int ms) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    std::array<uint8_t, 4096> buf;
    while (true) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            until - std::chrono::steady_clock::now()).count();
      pollfd p{stream_->lowest_layer().native_handle(), POLLIN, 0};
      if (left <= 0 || ::poll(&p, 1, static_cast<int>(left)) <= 0) return false;
      boost::system::error_code ec;
      (void)stream_->read_some(asio::buffer(buf), ec);
      if (ec) return true;
    }
  }

  // Reads frames until a hello arrives (true) or the link fails.
  bool ReadHello() {
    FrameDecoder d;
    std::array<uint8_t, 4096> buf;
    for (int i = 0; i < 100; ++i) {
      boost::system::error_code ec;
      const size_t n = stream_->read_some(asio::buffer(buf), ec);
      if (ec || !d.Feed(buf.data(), n).ok()) return false;
      while (auto f = d.Next()) {
        if (f->type == LinkFrameType::kHello) return true;
      }
    }
    return false;
  }

 private:
  asio::io_context io_;
  ssl::context ctx_;
  std::unique_ptr<ssl::stream<tcp::socket>> stream_;
};

// Party 1 of a two-party fleet is dialed by party 0; outsiders knock on party 1's port.
class OutsidePeerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fleet_ = StartFleet(2, &log_);
    ASSERT_NE(fleet_, nullptr);
  }
  void ExpectRefused(const OutsidePeer::Options& o, const std::string& log_needle) {
    OutsidePeer peer(o);
    (void)peer.Connect(fleet_->mesh(1).listen_port());
    EXPECT_TRUE(peer.ClosedWithoutHello());
    EXPECT_TRUE(log_.WaitFor({"connection from 127.0.0.1", "refused", log_needle}))
        << "no refusal logged containing: " << log_needle;
    // The fleet's own link is untouched.
    EXPECT_TRUE(fleet_->mesh(0).IsUp(1));
    EXPECT_TRUE(fleet_->mesh(1).IsUp(0));
  }
  CapturedLog log_;
  std::unique_ptr<LoopbackFleet> fleet_;
};

TEST_F(OutsidePeerTest, CertificateFromAnotherCaIsRefused) {
  auto other = TestPki::Create("another fleet");
  ASSERT_TRUE(other.ok());
  auto cred = other->Issue("p00");  // even with a fleet member's name
  ASSERT_TRUE(cred.ok());
  ExpectRefused({TlsCredentials{other->ca_cert_pem(), cred->cert_pem, cred->key_pem}, false},
                "certificate verify failed");
}

TEST_F(OutsidePeerTest, NoCertificateIsRefused) {
  ExpectRefused({std::nullopt, false}, "TLS handshake failed");
}

TEST_F(OutsidePeerTest, NameOutsideTheFleetIsRefused) {
  auto cred = fleet_->pki().Issue("p07");
  ASSERT_TRUE(cred.ok());
  ExpectRefused({TlsCredentials{"", cred->cert_pem, cred->key_pem}, false},
                "certificate names no peer of this fleet (its DNS names: p07)");
}

TEST_F(OutsidePeerTest, CommonNameWithoutSanIsRefused) {
  IssueOptions io;
  io.dns_san = false;
  io.common_name = "p00";
  auto cred = fleet_->pki().Issue("p00", io);
  ASSERT_TRUE(cred.ok());
  ExpectRefused({TlsCredentials{"", cred->cert_pem, cred->key_pem}, false},
                "its DNS names: none");
}

TEST_F(OutsidePeerTest, PeerOwnNameIsRefused) {
  // Party 1's own certificate presented back to it.
  ExpectRefused({fleet_->credentials(1), false}, "certificate names this peer itself ('p01')");
}

TEST_F(OutsidePeerTest, CertificateNamingThisPeerAndAnotherIsRefused) {
  // p00 dials p01 by the rule, so p01 would otherwise take this as p00 (it skipped its own name).
  IssueOptions io;
  io.extra_dns_names = {"p01"};
  auto cred = fleet_->pki().Issue("p00", io);
  ASSERT_TRUE(cred.ok()) << cred.status().ToString();
  ExpectRefused({TlsCredentials{"", cred->cert_pem, cred->key_pem}, false},
                "certificate names more than one peer of this fleet (its DNS names: p00, p01)");
}

TEST_F(OutsidePeerTest, DnsNamesAreEscapedInLogLines) {
  IssueOptions io;
  io.extra_dns_names = {"x\nFAKE: link up\x1b[31m\\"};
  auto cred = fleet_->pki().Issue("p07", io);
  ASSERT_TRUE(cred.ok()) << cred.status().ToString();
  ExpectRefused({TlsCredentials{"", cred->cert_pem, cred->key_pem}, false},
                "(its DNS names: p07, x\\x0aFAKE: link up\\x1b[31m\\x5c)");
  const std::string dump = log_.Dump();
  EXPECT_EQ(dump.find('\x1b'), std::string::npos);
  for (const auto& line : log_.sink->last_formatted()) {
    const std::string body = line.substr(0, line.size() - 1);  // the formatter's own newline
    EXPECT_EQ(body.find('\n'), std::string::npos) << "a certificate split a log line";
  }
}

TEST_F(OutsidePeerTest, ExpiredCertificateIsRefused) {
  IssueOptions io;
  io.expired = true;
  auto cred = fleet_->pki().Issue("p00", io);
  ASSERT_TRUE(cred.ok());
  ExpectRefused({TlsCredentials{"", cred->cert_pem, cred->key_pem}, false}, "expired");
}

TEST_F(OutsidePeerTest, Tls12IsRefused) {
  OutsidePeer peer({fleet_->credentials(0), true});
  const auto ec = peer.Connect(fleet_->mesh(1).listen_port());
  EXPECT_TRUE(ec) << "a TLS 1.2 handshake must fail";
  EXPECT_TRUE(log_.WaitFor({"refused", "TLS handshake failed", "unsupported protocol"}));
  EXPECT_TRUE(fleet_->mesh(0).IsUp(1));
}

// A mesh of its own for `self_id` with `credentials`, knowing `peers` (backoff 50 ms).
std::unique_ptr<PeerMesh> OwnMesh(IoThread& io, const TlsCredentials& credentials,
                                  const std::string& self_id, std::vector<PeerAddress> peers,
                                  CapturedLog& log, std::vector<std::string> unlinked = {}) {
  MeshOptions mo;
  mo.self_id = self_id;
  mo.peers = std::move(peers);
  mo.unlinked = std::move(unlinked);
  mo.backoff_initial = std::chrono::milliseconds(50);
  auto tls = MakeMeshTlsContext(credentials);
  EXPECT_TRUE(tls.ok()) << tls.status().ToString();
  if (!tls.ok()) return nullptr;
  auto mesh = PeerMesh::Create(io.io(), mo, *tls, log.logger);
  EXPECT_TRUE(mesh.ok()) << mesh.status().ToString();
  return mesh.ok() ? std::move(mesh).value() : nullptr;
}

TEST(DialingRule, PeerThatShouldBeDialedIsRefusedWhenItDials) {
  CapturedLog log;
  auto fleet = StartFleet(3, &log);
  ASSERT_NE(fleet, nullptr);
  // p02 must be dialed by p01; connecting to p01 with p02's certificate breaks the rule.
  OutsidePeer peer({fleet->credentials(2), false});
  (void)peer.Connect(fleet->mesh(1).listen_port());
  EXPECT_TRUE(peer.ClosedWithoutHello());
  EXPECT_TRUE(log.WaitFor({"refused", "by the dialing rule this peer ('p01') dials it"}));
}

// Committee mode: a client keeps no link with another client. Neither dials, a connection from
// one is refused, and WaitAllUp does not wait for it.
TEST(DialingRule, UnlinkedPeerIsRefusedAndNotWaitedFor) {
  CapturedLog log;
  auto fleet = StartFleet(3, &log);
  ASSERT_NE(fleet, nullptr);
  IoThread io;
  auto mesh = OwnMesh(io, fleet->credentials(1), "p01",
                      {{"p00", "127.0.0.1", 1}, {"p02", "127.0.0.1", fleet->mesh(2).listen_port()}},
                      log, {"p00"});
  ASSERT_NE(mesh, nullptr);
  ASSERT_TRUE(mesh->Listen().ok());
  mesh->StartDialing();
  EXPECT_FALSE(mesh->Linked(0));
  EXPECT_TRUE(mesh->Linked(2));
  EXPECT_FALSE(mesh->Links()[0].linked);
  EXPECT_TRUE(mesh->WaitAllUp(std::chrono::steady_clock::now() + std::chrono::seconds(10)));
  EXPECT_TRUE(mesh->IsUp(2));
  EXPECT_FALSE(mesh->IsUp(0));
  // p00 would dial p01 by the dialing rule, but this p01 keeps no link with it.
  OutsidePeer peer({fleet->credentials(0), false});
  (void)peer.Connect(mesh->listen_port());
  EXPECT_TRUE(peer.ClosedWithoutHello());
  EXPECT_TRUE(log.WaitFor({"refused", "keeps no link with it (committee mode"}));
  mesh->Stop();
}

TEST(DialingRule, DialedImpostorIsRefused) {
  // p00 expects p01 at an address where another fleet member (p02's certificate) answers.
  CapturedLog log;
  auto fleet = StartFleet(3, &log);
  ASSERT_NE(fleet, nullptr);
  IoThread io;
  auto mesh = OwnMesh(io, fleet->credentials(0), "p00",
                      {{"p01", "127.0.0.1", fleet->mesh(2).listen_port()}},  // p02 listens there
                      log);
  ASSERT_NE(mesh, nullptr);
  mesh->StartDialing();
  EXPECT_TRUE(log.WaitFor({"peer p01: link to 127.0.0.1", "certificate does not name the expected "
                           "peer 'p01' (its DNS names: p02)"}));
  EXPECT_FALSE(mesh->IsUp(1));
  mesh->Stop();
}

TEST(DialingRule, DialedPeerWhoseCertificateNamesTwoPeersIsRefused) {
  // p00 dials p01; the listener there has a certificate naming p01 and p02.
  CapturedLog log;
  auto fleet = StartFleet(3, &log);
  ASSERT_NE(fleet, nullptr);
  IssueOptions two;
  two.extra_dns_names = {"p02"};
  auto cred = fleet->pki().Issue("p01", two);
  ASSERT_TRUE(cred.ok()) << cred.status().ToString();
  IoThread io;
  auto listener = OwnMesh(io, {fleet->pki().ca_cert_pem(), cred->cert_pem, cred->key_pem}, "p01",
                          {{"p00", "127.0.0.1", 1}},  // p00 dials p01: never dialed
                          log);
  ASSERT_NE(listener, nullptr);
  ASSERT_TRUE(listener->Listen().ok());
  auto mesh = OwnMesh(io, fleet->credentials(0), "p00",
                      {{"p01", "127.0.0.1", listener->listen_port()},
                       {"p02", "127.0.0.1", 1}},  // in the fleet, never reached
                      log);
  ASSERT_NE(mesh, nullptr);
  mesh->StartDialing();
  EXPECT_TRUE(log.WaitFor({"peer p01: link to 127.0.0.1", "certificate names more than one peer "
                           "of this fleet (its DNS names: p01, p02)"}));
  EXPECT_FALSE(mesh->IsUp(1));
  mesh->Stop();
  listener->Stop();
}

// ---------------------------------------------------------------- handshake slots

// Opens `count` idle TCP connections to 127.0.0.1:port, from the loopback addresses `sources`
// in turn, that never start a TLS handshake.
std::vector<std::unique_ptr<tcp::socket>> IdleConnections(asio::io_context& io, uint16_t port,
                                                           int count,
                                                           const std::vector<std::string>& sources) {
  std::vector<std::unique_ptr<tcp::socket>> out;
  for (int i = 0; i < count; ++i) {
    auto s = std::make_unique<tcp::socket>(io);
    boost::system::error_code ec;
    s->open(tcp::v4(), ec);
    if (!ec) s->bind(tcp::endpoint(asio::ip::make_address(sources[i % sources.size()]), 0), ec);
    if (!ec) s->connect(tcp::endpoint(asio::ip::address_v4::loopback(), port), ec);
    EXPECT_FALSE(ec) << ec.message();
    out.push_back(std::move(s));
  }
  return out;
}

// A fleet of two; an attacker holds idle connections to p01; p00's certificate, presented from
// another loopback address, must still link (its hello comes back).
void ExpectPeerLinksDespiteIdleConnections(const std::vector<std::string>& attacker_sources,
                                           int idle_count, const char* peer_source) {
  CapturedLog log;
  auto fleet = StartFleet(2, &log);
  ASSERT_NE(fleet, nullptr);
  asio::io_context io;
  auto idle = IdleConnections(io, fleet->mesh(1).listen_port(), idle_count, attacker_sources);
  // Let p01 accept them all before the peer knocks (ordering only, not a timing assertion).
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  OutsidePeer peer({fleet->credentials(0), false});
  const auto ec = peer.Connect(fleet->mesh(1).listen_port(), peer_source);
  EXPECT_FALSE(ec) << ec.message();
  EXPECT_TRUE(peer.ReadHello()) << "idle connections locked the peer out; log:\n" << log.Dump();
}

TEST(HandshakeSlots, IdleConnectionsFromOneAddressDoNotLockOutAPeer) {
  ExpectPeerLinksDespiteIdleConnections({"127.0.0.1"}, 40, "127.0.0.2");
}

TEST(HandshakeSlots, IdleConnectionsFromManyAddressesDoNotLockOutAPeer) {
  // 8 addresses x 4 slots exceed the global bound of 16: the oldest are closed for newer ones.
  ExpectPeerLinksDespiteIdleConnections({"127.0.0.2", "127.0.0.3", "127.0.0.4", "127.0.0.5",
                                         "127.0.0.6", "127.0.0.7", "127.0.0.8", "127.0.0.9"},
                                        40, "127.0.0.10");
}

// Every party of a loopback fleet dials from 127.0.0.1, so the acceptor of many links sees more
// connections from one address than it has slots for and closes the oldest. Before: the oldest
// could be one whose certificate was verified and whose hello was out, so its dialer had it up
// and lost it (sim.033 hung in CI on the frames sent over it). Now a verified connection holds
// no slot: with one slot per address, every link of 8 parties is established once.
TEST(HandshakeSlots, AVerifiedConnectionIsNeverClosedForASlot) {
  for (int trial = 0; trial < 5; ++trial) {
    CapturedLog log;
    LoopbackFleetOptions o;
    o.parties = 8;
    o.max_pending_per_address = 1;
    o.log = log.logger;
    auto fleet = LoopbackFleet::Start(o);
    ASSERT_TRUE(fleet.ok()) << fleet.status().ToString();
    // Links a slot closed after their dialer had them up would come back later: give them time.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    std::string flapped;
    for (int i = 0; i < o.parties; ++i) {
      const auto links = (*fleet)->mesh(i).Links();
      for (int j = 0; j < o.parties; ++j) {
        if (j == i || (links[j].up && links[j].links_established == 1)) continue;
        flapped += " p" + std::to_string(i) + "-p" + std::to_string(j) + " (up " +
                   std::to_string(links[j].up) + ", established " +
                   std::to_string(links[j].links_established) + ")";
      }
    }
    const std::string dump = log.Dump();
    EXPECT_TRUE(flapped.empty() && dump.find("link down") == std::string::npos)
        << "trial " << trial << ":" << flapped << "\nlog:\n" << dump;
  }
}

// What an authenticated peer can make the acceptor hold when it opens connections and never
// says hello: with verified connections out of the slots, one at a time (each accept releases
// the verified ones before it, and the older of two from one peer is closed), not one per slot.
TEST(HandshakeSlots, AVerifiedConnectionWithoutHelloIsReplacedByTheNextFromItsPeer) {
  CapturedLog log;
  LoopbackFleetOptions o;
  o.parties = 2;
  o.timing.handshake_timeout = std::chrono::milliseconds(30000);  // not what closes them here
  o.timing.dead_after = std::chrono::milliseconds(30000);
  o.log = log.logger;
  auto fleet = LoopbackFleet::Start(o);
  ASSERT_TRUE(fleet.ok()) << fleet.status().ToString();
  std::vector<std::unique_ptr<OutsidePeer>> peers;
  for (int i = 0; i < 4; ++i) {
    peers.push_back(std::make_unique<OutsidePeer>(
        OutsidePeer::Options{(*fleet)->credentials(0), false}));
    ASSERT_FALSE(peers.back()->Connect((*fleet)->mesh(1).listen_port()));
    ASSERT_TRUE(peers.back()->ReadHello()) << i;
  }
  EXPECT_TRUE(peers[0]->ClosesWithin(5000));
  EXPECT_TRUE(peers[1]->ClosesWithin(5000));
  EXPECT_FALSE(peers[2]->ClosesWithin(1000)) << "the newest verified one is held";
  EXPECT_TRUE(log.WaitFor({"refused", "replaced by a newer connection from the same peer"}))
      << log.Dump();
  EXPECT_TRUE((*fleet)->mesh(0).IsUp(1));
  EXPECT_TRUE((*fleet)->mesh(1).IsUp(0));
}

// ---------------------------------------------------------------- reconnects and queues

uint16_t FreePort() {
  asio::io_context io;
  tcp::acceptor a(io, tcp::endpoint(asio::ip::address_v4::loopback(), 0));
  return a.local_endpoint().port();
}

struct StandaloneMesh {
  std::unique_ptr<IoThread> io = std::make_unique<IoThread>();
  std::unique_ptr<PeerMesh> mesh;
};

StandaloneMesh MakeMesh(const LoopbackFleet& fleet, int who, uint16_t listen_port,
                        uint16_t peer_port, CapturedLog& log) {
  StandaloneMesh m;
  MeshOptions mo;
  mo.self_id = fleet.id(who);
  mo.listen_port = listen_port;
  mo.backoff_initial = std::chrono::milliseconds(20);
  mo.backoff_max = std::chrono::milliseconds(400);
  mo.peers = {{fleet.id(1 - who), "127.0.0.1", peer_port}};
  auto tls = MakeMeshTlsContext(fleet.credentials(who));
  EXPECT_TRUE(tls.ok());
  auto mesh = PeerMesh::Create(m.io->io(), mo, *tls, log.logger);
  EXPECT_TRUE(mesh.ok()) << mesh.status().ToString();
  m.mesh = std::move(mesh).value();
  return m;
}

TEST(Reconnect, DialerRetriesUntilThePeerIsUpAndAfterItRestarts) {
  // Credentials from a (stopped) loopback fleet; two standalone meshes on fixed ports.
  auto fleet = StartFleet(2);
  ASSERT_NE(fleet, nullptr);
  CapturedLog log;
  const uint16_t port0 = FreePort(), port1 = FreePort();
  StandaloneMesh a = MakeMesh(*fleet, 0, port0, port1, log);
  ASSERT_TRUE(a.mesh->Listen().ok());
  a.mesh->StartDialing();  // p01 is not there yet: connection refused, retried with backoff
  EXPECT_TRUE(log.WaitFor({"peer p01: connect to 127.0.0.1:" + std::to_string(port1),
                           "failed"}));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int round = 0; round < 2; ++round) {
    StandaloneMesh b = MakeMesh(*fleet, 1, port1, port0, log);
    ASSERT_TRUE(b.mesh->Listen().ok()) << "round " << round;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    EXPECT_TRUE(a.mesh->WaitAllUp(until)) << "round " << round;
    EXPECT_TRUE(b.mesh->WaitAllUp(until)) << "round " << round;
    // The refused connects (round 0) and the lost link (round 1) are history once it is up.
    EXPECT_EQ(a.mesh->Links()[1].last_error, "") << "round " << round;
    b.mesh->Stop();  // p01 goes away; the next round starts a new p01 on the same port
    b.io->Stop();
    const auto down = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (a.mesh->IsUp(1) && std::chrono::steady_clock::now() < down) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_FALSE(a.mesh->IsUp(1));
  }
  EXPECT_GE(a.mesh->Links()[1].links_established, 2u);
  a.mesh->Stop();
}

// A listener that takes its time over a link change, as a busy transport or service may.
class SlowListener : public MeshListener {
 public:
  void OnMeshFrame(int, LinkFrame) override {}
  void OnLinkState(int, bool up) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    told_up_ = up;
  }
  bool told_up() const { return told_up_; }

 private:
  std::atomic<bool> told_up_{false};
};

TEST(LinkState, IsUpOnlyOnceTheListenerHasBeenTold) {
  // WaitAllUp returned once the link was set but before the listener heard of it, so a session
  // set-up started at once found the link "lost" in the transport (a CI flake).
  auto fleet = StartFleet(2);
  ASSERT_NE(fleet, nullptr);
  CapturedLog log;
  const uint16_t port0 = FreePort(), port1 = FreePort();
  StandaloneMesh a = MakeMesh(*fleet, 0, port0, port1, log);
  StandaloneMesh b = MakeMesh(*fleet, 1, port1, port0, log);
  SlowListener slow_a, slow_b;
  a.mesh->SetListener(&slow_a);
  b.mesh->SetListener(&slow_b);
  ASSERT_TRUE(a.mesh->Listen().ok());
  ASSERT_TRUE(b.mesh->Listen().ok());
  a.mesh->StartDialing();
  b.mesh->StartDialing();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  bool a_up = false, b_up = false;
  while ((!a_up || !b_up) && std::chrono::steady_clock::now() < until) {
    // A deadline of now: the state at this instant, polled through the listener's sleep.
    if (!a_up && a.mesh->WaitAllUp(std::chrono::steady_clock::now())) {
      a_up = true;
      EXPECT_TRUE(slow_a.told_up());
    }
    if (!b_up && b.mesh->IsUp(0)) {
      b_up = true;
      EXPECT_TRUE(slow_b.told_up());
      EXPECT_TRUE(b.mesh->Links()[0].up);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_TRUE(a_up && b_up);
  for (StandaloneMesh* m : {&a, &b}) {
    m->mesh->Stop();
    m->io->Stop();
  }
}

TEST(Reconnect, AnAbortSentWhileTheLinkWasDownArrivesOnceItIsUp) {
  // A party stopped mid-auction (SIGSTOP) loses its links; the others abort without it. When it
  // continues, its links may come back before it notices they were lost, so it must get the
  // aborts again, or it waits in the dead session until the progress bound.
  auto fleet = StartFleet(2);
  ASSERT_NE(fleet, nullptr);
  CapturedLog log;
  const uint16_t port0 = FreePort(), port1 = FreePort();
  StandaloneMesh a = MakeMesh(*fleet, 0, port0, port1, log);
  TlsTransport ta(*a.mesh);
  ASSERT_TRUE(a.mesh->Listen().ok());
  a.mesh->StartDialing();
  const uint64_t session = 77;
  const privauction::Bytes abort = privauction::EncodeAbort(
      privauction::AbortInfo{session, 12, 1, StatusCode::kUnavailable, 0});
  ta.SendAbort(session, abort);  // p01 is not up: this one is lost
  StandaloneMesh b = MakeMesh(*fleet, 1, port1, port0, log);
  TlsTransport tb(*b.mesh);
  ASSERT_TRUE(b.mesh->Listen().ok());
  b.mesh->StartDialing();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  ASSERT_TRUE(b.mesh->WaitAllUp(until));
  auto got = tb.CollectAborts(session, until);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].first, 0);
  EXPECT_EQ(got[0].second, abort);
  // The link comes up again (p00 restarts its side): sent again, but kept once.
  a.mesh->Disconnect(1, "test: drop the link");
  const auto again = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (a.mesh->Links()[1].links_established < 2 && std::chrono::steady_clock::now() < again) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(b.mesh->WaitAllUp(again));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(tb.CollectAborts(session, std::chrono::steady_clock::now()).size(), 1u);
  for (StandaloneMesh* m : {&a, &b}) {
    m->mesh->Stop();
    m->io->Stop();
  }
}

TEST(SendQueue, IsBoundedAndAFullQueueIsUnavailable) {
  LoopbackFleetOptions o;
  o.parties = 2;
  o.relay = RelayOptions{};
  o.timing.max_queue_bytes = 1 << 20;
  auto fleet = LoopbackFleet::Start(o);
  ASSERT_TRUE(fleet.ok());
  RelayOptions stall;
  stall.one_way_delay = std::chrono::hours(1);
  (*fleet)->relay(0, 1)->SetOptions(stall);
  // Socket buffers and the relay's 8 MiB take some; then the 1 MiB queue fills (bounded loop).
  Status s;
  int sent = 0;
  for (; sent < 4000 && s.ok(); ++sent) {
    s = (*fleet)->transport(0).Send(1, 5, static_cast<uint64_t>(sent), Bytes(16 * 1024, 0));
    if (sent % 64 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(s.code(), StatusCode::kUnavailable) << "sent " << sent << " frames of 16 KiB";
  EXPECT_NE(s.message().find("send queue is full"), std::string::npos) << s.message();
  EXPECT_TRUE((*fleet)->mesh(0).IsUp(1));  // a full queue is not a dead link (yet)
}

// ---------------------------------------------------------------- malformed frames

class MalformedFrameTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fleet_ = StartFleet(2, &log_);
    ASSERT_NE(fleet_, nullptr);
  }
  // The real p00 is gone; the test connects with its genuine certificate, exchanges hellos,
  // then sends `bytes`, and expects party 1 to close that link with a log line containing
  // `needle` and to go on serving (a fresh connection is accepted).
  void ExpectClosed(const Bytes& bytes, const std::string& needle) {
    fleet_->Kill(0);
    {
      OutsidePeer peer({fleet_->credentials(0), false});
      ASSERT_FALSE(peer.Connect(fleet_->mesh(1).listen_port()));
      Bytes hello = EncodeLinkFrame(LinkFrameType::kHello, 0, 0, 0,
                                    reinterpret_cast<const uint8_t*>("p00"), 3);
      ASSERT_FALSE(peer.Write(hello));
      ASSERT_TRUE(peer.ReadHello());
      (void)peer.Write(bytes);
      EXPECT_TRUE(log_.WaitFor({"peer p00: link down", needle})) << needle << "\n" << log_.Dump();
      EXPECT_TRUE(peer.ClosedWithoutHello());
    }
    OutsidePeer again({fleet_->credentials(0), false});
    ASSERT_FALSE(again.Connect(fleet_->mesh(1).listen_port()));
    EXPECT_TRUE(again.ReadHello());
  }
  CapturedLog log_;
  std::unique_ptr<LoopbackFleet> fleet_;
};

TEST_F(MalformedFrameTest, UnknownTypeClosesTheLink) {
  Bytes f = EncodeLinkFrame(LinkFrameType::kData, 1, 0, 0, nullptr, 0);
  f[5] = 9;
  ExpectClosed(f, "malformed frame: link frame: unknown type 9");
}

TEST_F(MalformedFrameTest, OversizedFrameClosesTheLink) {
  Bytes f = EncodeLinkFrame(LinkFrameType::kData, 1, 0, 0, nullptr, 0);
  privauction::Bytes len;
  privauction::PutU32(len, 0x7fffffff);
  std::copy(len.begin(), len.end(), f.begin());
  ExpectClosed(f, "exceeds the maximum frame size");
}

TEST_F(MalformedFrameTest, WrongSenderClosesTheLink) {
  ExpectClosed(EncodeLinkFrame(LinkFrameType::kData, 1, 0, 1, nullptr, 0),
               "out of protocol: data frame claims sender 1");
}

TEST_F(MalformedFrameTest, SecondHelloClosesTheLink) {
  ExpectClosed(EncodeLinkFrame(LinkFrameType::kHello, 0, 0, 0,
                               reinterpret_cast<const uint8_t*>("p00"), 3),
               "out of protocol: second hello");
}

TEST_F(MalformedFrameTest, BadHeartbeatClosesTheLink) {
  const uint8_t junk[] = {1, 2, 3};
  ExpectClosed(EncodeLinkFrame(LinkFrameType::kHeartbeat, 0, 0, 0, junk, 3),
               "out of protocol: heartbeat");
}

TEST_F(MalformedFrameTest, FloodOfParkedFramesClosesTheLink) {
  // Valid frames for steps party 1 never reaches: past 256 MiB parked, the link is closed.
  Bytes flood;
  for (uint64_t step = 0; step < 300; ++step) {
    Bytes f = EncodeLinkFrame(LinkFrameType::kData, 3, 1000 + step, 0, nullptr, 0);
    f.resize(f.size() + (1 << 20));
    privauction::Bytes len;
    privauction::PutU32(len, static_cast<uint32_t>(24 + (1 << 20)));
    std::copy(len.begin(), len.end(), f.begin());
    flood.insert(flood.end(), f.begin(), f.end());
  }
  ExpectClosed(flood, "out of protocol: more than 256 MiB of frames parked from this peer");
  EXPECT_EQ(fleet_->transport(1).mailbox().parked_bytes(0), 0u);  // the flood was dropped
}

TEST_F(MalformedFrameTest, AbortNamingAPartyOutsideTheFleetClosesTheLink) {
  // Before: culprit 0x7fffffff was adopted by the abort agreement and indexed the daemon's
  // party tables, killing every daemon of the session (SIGSEGV).
  const privauction::Bytes abort = privauction::EncodeAbort(
      privauction::AbortInfo{3, 0, 0x7fffffff, StatusCode::kUnavailable, 0});
  ExpectClosed(EncodeLinkFrame(LinkFrameType::kAbort, 3, 0, 0, abort.data(), abort.size()),
               "out of protocol: abort frame names culprit 2147483647, outside -1..1");
  EXPECT_EQ(fleet_->transport(1).mailbox().abort_entries(), 0u);
}

TEST_F(MalformedFrameTest, FloodOfEmptyFramesClosesTheLinkAtTheFrameBound) {
  // Before: empty frames cost nothing against the byte bound (two million grew a daemon by
  // 190 MB). Each parked frame now counts, and at most 4096 may be parked.
  Bytes flood;
  for (uint64_t step = 1; step <= 5000; ++step) {
    Bytes f = EncodeLinkFrame(LinkFrameType::kData, 3, step, 0, nullptr, 0);
    flood.insert(flood.end(), f.begin(), f.end());
  }
  ExpectClosed(flood, "out of protocol: more than 4096 frames parked from this peer");
  EXPECT_EQ(fleet_->transport(1).mailbox().parked_frames(0), 0u);
}

TEST_F(MalformedFrameTest, FarFutureStepClosesTheLink) {
  ExpectClosed(EncodeLinkFrame(LinkFrameType::kData, 3, uint64_t{1} << 40, 0, nullptr, 0),
               "out of protocol: data frame for step 1099511627776, more than 1048576 steps");
}

TEST_F(MalformedFrameTest, FramesForManySessionsCloseTheLink) {
  Bytes flood;
  for (uint64_t session = 1; session <= 10; ++session) {
    Bytes f = EncodeLinkFrame(LinkFrameType::kData, session, 1, 0, nullptr, 0);
    flood.insert(flood.end(), f.begin(), f.end());
  }
  ExpectClosed(flood, "out of protocol: frames for more than 3 sessions parked from this peer");
}

TEST_F(MalformedFrameTest, DataBeforeHelloIsRefused) {
  fleet_->Kill(0);
  OutsidePeer peer({fleet_->credentials(0), false});
  ASSERT_FALSE(peer.Connect(fleet_->mesh(1).listen_port()));
  (void)peer.Write(EncodeLinkFrame(LinkFrameType::kData, 1, 0, 0, nullptr, 0));
  EXPECT_TRUE(log_.WaitFor({"connection from 127.0.0.1", "refused",
                            "out of protocol: data frame before hello"}))
      << log_.Dump();
}

TEST_F(MalformedFrameTest, SilentConnectionIsClosedAtTheHandshakeDeadline) {
  LoopbackFleetOptions o;
  o.parties = 2;
  o.log = log_.logger;
  o.timing.handshake_timeout = std::chrono::milliseconds(300);
  auto fleet = LoopbackFleet::Start(o);
  ASSERT_TRUE(fleet.ok());
  asio::io_context io;
  tcp::socket s(io);
  s.connect(tcp::endpoint(asio::ip::address_v4::loopback(), (*fleet)->mesh(1).listen_port()));
  EXPECT_TRUE(log_.WaitFor({"refused", "TLS handshake and hello not finished within 300 ms"}))
      << log_.Dump();
}

// ---------------------------------------------------------------- a party lost mid-auction

struct LossRun {
  std::vector<privauction::PartyOutcome> outcomes;
  std::vector<double> end_ms_after_fault;  // per party
};

// Runs a long fixed-iteration auction on `fleet` and applies `fault` to party `victim` once
// the auction is under way.
// Failure detection as in the daemon (doc/threat-model.md, "Failures"), with short bounds: the
// fleet's dead-after (StartFleet: 1.5 s), `progress` for a live peer stuck at one step, and a
// receive ceiling of 60 s that none of these tests should reach.
LossRun RunWithFault(LoopbackFleet& fleet, int robots, int victim,
                     const std::function<void()>& fault,
                     std::vector<privauction::FaultPlan> plans = {},
                     std::chrono::milliseconds progress = std::chrono::milliseconds(2000)) {
  const int parties = fleet.parties();
  for (int i = 0; i < parties; ++i) fleet.transport(i).SetProgressBound(progress);
  privauction::ClusterOptions copts;
  copts.faults = std::move(plans);
  copts.parties = parties;
  copts.engine.receive_timeout = std::chrono::milliseconds(60000);
  copts.engine.session = 77;
  privauction::AuctionParams params;
  params.ell = 11;
  params.fixed_iterations = 400;  // long enough to be cut, whatever the machine's speed
  const auto values = RandomValues(robots, robots, 5);
  std::atomic<bool> faulted{false};
  std::chrono::steady_clock::time_point fault_time;
  std::vector<std::chrono::steady_clock::time_point> end(parties);
  auto body = [&](privauction::PartyContext& ctx) -> Status {
    auto& e = ctx.engine();
    const auto row = e.self() < robots ? values[e.self()] : std::vector<int64_t>{};
    Status s = privauction::RunAuction(e, privauction::AuctionShape{robots, robots}, params, row)
                   .status();
    end[e.self()] = std::chrono::steady_clock::now();
    return s;
  };
  std::thread killer([&] {
    // Wait until party 0 is well into the auction (bounded).
    for (int i = 0; i < 200 && !faulted; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      uint64_t sent = 0;
      for (const auto& l : fleet.mesh(0).Links()) sent += l.bytes_sent;
      if (sent > 400'000 || i == 199) {
        fault_time = std::chrono::steady_clock::now();
        fault();
        faulted = true;
      }
    }
  });
  auto outs = privauction::RunParties(privauction::Field::Mersenne127(), copts,
                                      fleet.transports(), body);
  killer.join();
  EXPECT_TRUE(outs.ok());
  LossRun run;
  run.outcomes = std::move(outs).value();
  for (int i = 0; i < parties; ++i) {
    run.end_ms_after_fault.push_back(
        std::chrono::duration<double, std::milli>(end[i] - fault_time).count());
  }
  (void)victim;
  return run;
}

void ExpectSameAbortWithinDeadline(const LossRun& run, int victim, double deadline_ms) {
  std::optional<privauction::AbortInfo> agreed;
  for (size_t i = 0; i < run.outcomes.size(); ++i) {
    if (static_cast<int>(i) == victim) continue;
    const Status& s = run.outcomes[i].status;
    ASSERT_EQ(s.code(), StatusCode::kAborted) << "party " << i << ": " << s.ToString();
    ASSERT_TRUE(s.abort_info().has_value());
    if (!agreed) agreed = *s.abort_info();
    EXPECT_EQ(*s.abort_info(), *agreed) << "party " << i << " reports another abort";
    EXPECT_LT(run.end_ms_after_fault[i], deadline_ms) << "party " << i;
  }
  ASSERT_TRUE(agreed.has_value());
  EXPECT_EQ(agreed->culprit, victim);
}

TEST(PartyLoss, KilledPartyEndsTheAuctionEverywhereWithOneAbort) {
  auto fleet = StartFleet(5);
  ASSERT_NE(fleet, nullptr);
  const int victim = 2;
  LossRun run = RunWithFault(*fleet, 3, victim, [&] { fleet->Kill(victim); });
  // A closed TCP link is noticed at once: the abort grace and some scheduling slack.
  ExpectSameAbortWithinDeadline(run, victim, 1500);
  EXPECT_EQ(run.outcomes[0].status.abort_info()->cause, StatusCode::kUnavailable);
}

TEST(PartyLoss, SilentPartyIsDeadAfterTheDeadLinkDeadline) {
  // Party 2 stays connected but stops answering, as a process stopped with SIGSTOP: every byte
  // to and from it is held back.
  RelayOptions relay;
  auto fleet = StartFleet(4, nullptr, relay);
  ASSERT_NE(fleet, nullptr);
  const int victim = 2;
  LossRun run = RunWithFault(*fleet, 3, victim, [&] {
    RelayOptions stall;
    stall.one_way_delay = std::chrono::hours(1);
    for (int j = 0; j < fleet->parties(); ++j) {
      if (j != victim) fleet->relay(j, victim)->SetOptions(stall);
    }
  }, {}, std::chrono::milliseconds(10000));
  // Dead-link deadline 1.5 s, plus the abort grace and slack; not the progress bound (2 s).
  ExpectSameAbortWithinDeadline(run, victim, 1500 + 1000);
  EXPECT_EQ(run.outcomes[0].status.abort_info()->cause, StatusCode::kUnavailable);
}

TEST(PartyLoss, CorruptedTlsRecordsEndTheAuctionWithOneAbort) {
  // Bit flips on the wire between parties 0 and 1: TLS rejects the record, the link closes, and
  // the auction ends with one abort (blaming one of the two ends) instead of a wrong result.
  RelayOptions relay;
  auto fleet = StartFleet(4, nullptr, relay);
  ASSERT_NE(fleet, nullptr);
  LossRun run = RunWithFault(*fleet, 3, -1, [&] {
    RelayOptions corrupt;
    corrupt.corrupt_probability = 1;
    fleet->relay(0, 1)->SetOptions(corrupt);
  });
  std::optional<privauction::AbortInfo> agreed;
  for (const auto& out : run.outcomes) {
    ASSERT_EQ(out.status.code(), StatusCode::kAborted) << out.status.ToString();
    if (!agreed) agreed = *out.status.abort_info();
    EXPECT_EQ(*out.status.abort_info(), *agreed);
  }
  EXPECT_TRUE(agreed->culprit == 0 || agreed->culprit == 1) << agreed->culprit;
  for (double ms : run.end_ms_after_fault) EXPECT_LT(ms, 4000);
}

TEST(PartyLoss, FramesDroppedAboveTlsEndWithOneAbort) {
  // FaultyTransport wraps TlsTransport: party 1 stops sending data frames at step 40 (and
  // stays silent), as a process that hangs would.
  auto fleet = StartFleet(5);
  ASSERT_NE(fleet, nullptr);
  std::vector<privauction::FaultPlan> plans(5);
  plans[1].drop_from_step = 40;
  plans[1].silent = true;
  LossRun run = RunWithFault(*fleet, 3, 1, [] {}, plans);
  std::optional<privauction::AbortInfo> agreed;
  for (int i = 0; i < 5; ++i) {
    if (i == 1) continue;
    const Status& s = run.outcomes[i].status;
    ASSERT_EQ(s.code(), StatusCode::kAborted) << s.ToString();
    if (!agreed) agreed = *s.abort_info();
    EXPECT_EQ(*s.abort_info(), *agreed);
  }
  EXPECT_EQ(agreed->culprit, 1);
  EXPECT_EQ(agreed->step, 40u);
  EXPECT_EQ(agreed->cause, StatusCode::kDeadlineExceeded);
}

// Party 1 hangs at step 40 with its process and links alive: it keeps heartbeating (so it is
// not dead) but never sends that step's data. Everyone, party 1 included, ends with one abort
// blaming it at the progress bound; while they wait, the transport says for whom and that the
// peer is alive at an earlier step.
TEST(PartyLoss, StuckPeerWithLinksUpIsCutOffAtTheProgressBound) {
  auto fleet = StartFleet(4);
  ASSERT_NE(fleet, nullptr);
  std::vector<privauction::FaultPlan> plans(4);
  plans[1].stall_at_step = 40;
  const auto progress = std::chrono::milliseconds(2500);
  std::atomic<bool> seen_wait{false};
  std::atomic<bool> done{false};
  std::thread watcher([&] {
    for (int i = 0; i < 1000 && !done; ++i) {  // at most 10 s
      const TlsTransport::WaitState w = fleet->transport(0).Waiting();
      if (w.waiting && w.peer == 1 && w.step == 40 &&
          std::chrono::steady_clock::now() - w.since > std::chrono::milliseconds(1000)) {
        EXPECT_TRUE(w.peer_up);
        EXPECT_EQ(w.peer_id, fleet->id(1));
        EXPECT_TRUE(w.peer_progress_known);
        EXPECT_LT(w.peer_step, 40u);  // its last step with data: it never entered step 40's send
        seen_wait = true;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
  const auto start = std::chrono::steady_clock::now();
  LossRun run = RunWithFault(*fleet, 3, -1, [] {}, plans, progress);
  const double total_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  done = true;
  watcher.join();
  EXPECT_TRUE(seen_wait);
  std::optional<privauction::AbortInfo> agreed;
  for (int i = 0; i < 4; ++i) {
    const Status& s = run.outcomes[i].status;
    ASSERT_EQ(s.code(), StatusCode::kAborted) << "party " << i << ": " << s.ToString();
    if (!agreed) agreed = *s.abort_info();
    EXPECT_EQ(*s.abort_info(), *agreed) << "party " << i;
  }
  EXPECT_EQ(agreed->culprit, 1);
  EXPECT_EQ(agreed->step, 40u);
  EXPECT_EQ(agreed->cause, StatusCode::kDeadlineExceeded);
  EXPECT_GE(total_ms, progress.count());  // not before the bound
  EXPECT_LT(total_ms, 30000);             // long before the 60 s ceiling
  std::printf("stuck peer cut off %.0f ms after the start (progress bound %lld ms)\n", total_ms,
              static_cast<long long>(progress.count()));
}

// Slow is not dead: party 2 spends 4 s in one step (a long local computation), longer than the
// dead-link deadline (1.5 s), while its io thread keeps heartbeating. The auction finishes.
TEST(PartyLoss, PeerBusyLongerThanDeadAfterIsNotDead) {
  auto fleet = StartFleet(4);
  ASSERT_NE(fleet, nullptr);
  std::vector<privauction::FaultPlan> plans(4);
  plans[2].pause_at_step = 30;
  plans[2].pause_for = std::chrono::milliseconds(4000);
  privauction::ClusterOptions copts;
  copts.faults = plans;
  copts.parties = 4;
  copts.engine.receive_timeout = std::chrono::milliseconds(60000);
  copts.engine.session = 78;
  for (int i = 0; i < 4; ++i) fleet->transport(i).SetProgressBound(std::chrono::seconds(20));
  privauction::AuctionParams params;
  params.ell = 11;
  const auto values = RandomValues(3, 3, 6);
  std::vector<std::optional<int>> tasks(3);
  auto body = [&](privauction::PartyContext& ctx) -> Status {
    auto& e = ctx.engine();
    const auto row = e.self() < 3 ? values[e.self()] : std::vector<int64_t>{};
    auto out = privauction::RunAuction(e, privauction::AuctionShape{3, 3}, params, row);
    if (out.ok() && e.self() < 3) tasks[e.self()] = out->task;
    return out.status();
  };
  const auto start = std::chrono::steady_clock::now();
  auto outs = privauction::RunParties(privauction::Field::Mersenne127(), copts,
                                      fleet->transports(), body);
  ASSERT_TRUE(outs.ok());
  for (const auto& o : *outs) ASSERT_TRUE(o.status.ok()) << o.status.ToString();
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(4000));
  auto ref = privauction::PlainBertsekas(values, params.ell, params.schedule, params.max_iterations,
                                         params.bertsekas);
  ASSERT_TRUE(ref.ok());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(tasks[i].value_or(-1), ref->assignment[i]);
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      if (i != j) {
        EXPECT_TRUE(fleet->mesh(i).IsUp(j)) << i << " -> " << j;
      }
    }
  }
}

// ---------------------------------------------------------------- refusal log

// What the refusal log said about the connections from `source` (an IP address).
struct RefusalLines {
  int logged = 0;      // "connection from SOURCE:PORT refused: REASON"
  int counts = 0;      // "connection from SOURCE: N more refused in the last ..."
  uint64_t total = 0;  // the refusals these lines account for
};

RefusalLines ReadRefusals(const CapturedLog& log, const std::string& source) {
  RefusalLines r;
  const std::string count_prefix = "connection from " + source + ": ";
  const std::string line_prefix = "connection from " + source + ":";
  for (const auto& line : log.sink->last_formatted()) {
    if (size_t at = line.find(count_prefix); at != std::string::npos) {
      if (line.find(" more refused in the last ", at) == std::string::npos) continue;
      ++r.counts;
      r.total += std::strtoull(line.c_str() + at + count_prefix.size(), nullptr, 10);
    } else if (size_t at = line.find(line_prefix); at != std::string::npos &&
               line.find(" refused: ", at) != std::string::npos) {
      ++r.logged;
      ++r.total;
    }
  }
  return r;
}

bool WaitUntil(const std::function<bool()>& done, std::chrono::milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// A listening "p01" of its own with the fleet's credentials (p00 dials p01, so it dials no one).
std::unique_ptr<PeerMesh> ListeningMesh(IoThread& io, const LoopbackFleet& fleet, MeshOptions mo,
                                        CapturedLog& log) {
  mo.self_id = "p01";
  mo.peers = {{"p00", "127.0.0.1", 1}};
  auto tls = MakeMeshTlsContext(fleet.credentials(1));
  EXPECT_TRUE(tls.ok()) << tls.status().ToString();
  if (!tls.ok()) return nullptr;
  auto mesh = PeerMesh::Create(io.io(), mo, *tls, log.logger);
  EXPECT_TRUE(mesh.ok()) << mesh.status().ToString();
  if (!mesh.ok()) return nullptr;
  EXPECT_TRUE((*mesh)->Listen().ok());
  return std::move(mesh).value();
}

// Connects from `source`, sends bytes that are no TLS handshake, and waits until the mesh closes
// the connection (so that each is refused before the next one knocks).
void GarbageConnection(uint16_t port, const std::string& source) {
  asio::io_context io;
  tcp::socket s(io);
  boost::system::error_code ec;
  s.open(tcp::v4(), ec);
  if (!ec) s.bind(tcp::endpoint(asio::ip::make_address(source), 0), ec);
  if (!ec) s.connect(tcp::endpoint(asio::ip::address_v4::loopback(), port), ec);
  ASSERT_FALSE(ec) << ec.message();
  timeval tv{5, 0};
  setsockopt(s.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  const std::string garbage = "this is no TLS handshake\r\n";
  asio::write(s, asio::buffer(garbage), ec);
  std::array<uint8_t, 256> buf;
  while (!ec) s.read_some(asio::buffer(buf), ec);
}

// Before: one warning per refused connection; 200 idle connections a second from one address
// wrote 4,600 lines in 12 s, and journald's rate limit then dropped the daemon's real messages.
TEST(RefusalLog, FailedHandshakesFromOneAddressAreLoggedOnceAndCounted) {
  auto fleet = StartFleet(2);  // for its credentials
  ASSERT_NE(fleet, nullptr);
  CapturedLog log;
  IoThread io;
  MeshOptions mo;
  mo.refusal_log_interval = std::chrono::milliseconds(1000);
  auto mesh = ListeningMesh(io, *fleet, mo, log);
  ASSERT_NE(mesh, nullptr);
  const std::string source = "127.0.0.3";
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 50; ++i) GarbageConnection(mesh->listen_port(), source);
  // Intervals the 50 could span: 1 wherever 50 loopback connections take less than a second.
  const int intervals = 1 + static_cast<int>((std::chrono::steady_clock::now() - start) /
                                             mo.refusal_log_interval);
  EXPECT_TRUE(WaitUntil([&] { return ReadRefusals(log, source).total >= 50; },
                        std::chrono::seconds(10)))
      << log.Dump();
  const RefusalLines r = ReadRefusals(log, source);
  EXPECT_EQ(r.total, 50u) << log.Dump();
  EXPECT_GE(r.logged, 1);
  EXPECT_LE(r.logged, intervals) << log.Dump();
  EXPECT_GE(r.counts, 1);
  EXPECT_LE(r.counts, intervals) << log.Dump();
  EXPECT_TRUE(log.WaitFor({"connection from 127.0.0.3: ", " more refused in the last 1 s (last: "
                           "TLS handshake failed"}))
      << log.Dump();
  // Once its interval is over, the next refusal from that address is logged again.
  std::this_thread::sleep_for(mo.refusal_log_interval + std::chrono::milliseconds(100));
  GarbageConnection(mesh->listen_port(), source);
  EXPECT_TRUE(WaitUntil([&] { return ReadRefusals(log, source).logged == r.logged + 1; },
                        std::chrono::seconds(5)))
      << log.Dump();
  mesh->Stop();
}

// Before: with every handshake slot taken, each new connection logged "N handshakes pending,
// closing the oldest" as a warning, besides the refusal of the one it closed.
TEST(RefusalLog, HandshakeSlotEvictionsAreCountedNotLoggedOneByOne) {
  auto fleet = StartFleet(2);
  ASSERT_NE(fleet, nullptr);
  CapturedLog log;
  IoThread io;
  MeshOptions mo;
  mo.max_pending_handshakes = 2;
  mo.refusal_log_interval = std::chrono::milliseconds(1000);
  mo.timing.handshake_timeout = std::chrono::seconds(60);  // only evictions close them
  auto mesh = ListeningMesh(io, *fleet, mo, log);
  ASSERT_NE(mesh, nullptr);
  const std::string source = "127.0.0.4";
  asio::io_context client_io;
  const auto start = std::chrono::steady_clock::now();
  auto idle = IdleConnections(client_io, mesh->listen_port(), 40, {source});
  EXPECT_TRUE(WaitUntil([&] { return ReadRefusals(log, source).total >= 38; },
                        std::chrono::seconds(10)))
      << log.Dump();
  const int intervals = 1 + static_cast<int>((std::chrono::steady_clock::now() - start) /
                                             mo.refusal_log_interval);
  const RefusalLines r = ReadRefusals(log, source);
  EXPECT_EQ(r.total, 38u) << log.Dump();  // 40 connections, 2 slots
  EXPECT_LE(r.logged, intervals) << log.Dump();
  EXPECT_TRUE(log.WaitFor({"connection from 127.0.0.4: ", " more refused in the last 1 s (last: "
                           "handshake slot taken by a newer connection)"}))
      << log.Dump();
  for (const auto& line : log.sink->last_formatted()) {
    if (line.find("handshakes pending") != std::string::npos) {
      EXPECT_NE(line.find("[debug]"), std::string::npos) << line;
    }
  }
  mesh->Stop();
}

// Many source addresses cannot grow the table (nor the log): with 4 tracked, the refusals from
// the other 4 addresses are counted together in one line.
TEST(RefusalLog, AddressTableIsBounded) {
  auto fleet = StartFleet(2);
  ASSERT_NE(fleet, nullptr);
  CapturedLog log;
  IoThread io;
  MeshOptions mo;
  mo.refusal_log_addresses = 4;
  mo.refusal_log_interval = std::chrono::seconds(60);  // nothing ends before Stop
  auto mesh = ListeningMesh(io, *fleet, mo, log);
  ASSERT_NE(mesh, nullptr);
  for (int a = 11; a <= 18; ++a) {
    const std::string source = "127.0.0." + std::to_string(a);
    for (int i = 0; i < 3; ++i) GarbageConnection(mesh->listen_port(), source);
  }
  // The last refusal reaches the mesh's strand just after its connection closed (ordering only).
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  mesh->Stop();  // ends the open intervals: their counts are logged
  EXPECT_TRUE(log.WaitFor({"connections from more than 4 addresses at once: 12 refused from the "
                           "others in the last 60 s (last: from 127.0.0.18:",
                           "TLS handshake failed"}))
      << log.Dump();
  for (int a = 11; a <= 14; ++a) {
    const std::string source = "127.0.0." + std::to_string(a);
    EXPECT_TRUE(log.WaitFor({"connection from " + source + ": 2 more refused in the last 60 s"}))
        << log.Dump();
    const RefusalLines r = ReadRefusals(log, source);
    EXPECT_EQ(r.logged, 1) << source;
    EXPECT_EQ(r.total, 3u) << source;
  }
  for (int a = 15; a <= 18; ++a) {
    const RefusalLines r = ReadRefusals(log, "127.0.0." + std::to_string(a));
    EXPECT_EQ(r.logged + r.counts, 0) << a << "\n" << log.Dump();
  }
}

}  // namespace
}  // namespace privauctiond::net
