// DaemonConfig from TOML: the shipped file, defaults, and every class of error with its line.
#include "privauctiond/config.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace privauctiond {
namespace {

// A minimal valid fleet of three; `extra` is appended (new sections or [[peers]]).
std::string Minimal(const std::string& extra = "") {
  return "[peer]\n"                                  // 1
         "id = \"robot-01\"\n"                       // 2
         "[tls]\n"                                   // 3
         "ca = \"/etc/privauctiond/ca.pem\"\n"       // 4
         "certificate = \"/etc/privauctiond/r.pem\"\n"  // 5
         "key = \"/etc/privauctiond/r.key\"\n"       // 6
         "[[peers]]\n"                               // 7
         "id = \"robot-02\"\n"                       // 8
         "address = \"192.0.2.2:7300\"\n"            // 9
         "[[peers]]\n"                               // 10
         "id = \"helper-01\"\n"                      // 11
         "role = \"helper\"\n"                       // 12
         "address = \"[2001:db8::1]:7301\"\n"        // 13
         + extra;                                    // 14...
}

std::string ErrorOf(const std::string& text) {
  auto r = ParseConfig(text, "test.conf");
  EXPECT_FALSE(r.ok()) << text;
  return r.ok() ? "" : r.status().message();
}

#define EXPECT_ERROR(text, needle)                                  \
  do {                                                              \
    const std::string e = ErrorOf(text);                            \
    EXPECT_NE(e.find(needle), std::string::npos) << "error: " << e; \
  } while (0)

TEST(ConfigTest, QuorumAndGatheringWindow) {
  auto c = ParseConfig(Minimal(), "test.conf");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->auction.quorum, 0);
  EXPECT_EQ(c->auction.gather, std::chrono::milliseconds(3000));
  EXPECT_EQ(QuorumOf(c->auction, 2), 2);
  EXPECT_EQ(QuorumOf(c->auction, 7), 4);
  EXPECT_EQ(QuorumOf(c->auction, 8), 5);
  auto d = ParseConfig(Minimal("[auction]\nquorum = 2\ngather_ms = 0\n"), "test.conf");
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(QuorumOf(d->auction, 2), 2);
  EXPECT_EQ(d->auction.gather, std::chrono::milliseconds(0));
}

TEST(ConfigTest, ShippedFileParses) {
  auto c = LoadConfig(PRIVAUCTION_SOURCE_DIR "/etc/privauctiond.conf");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->self_id, "robot-01");
  EXPECT_EQ(c->role, PeerRole::kRobot);
  ASSERT_EQ(c->peers.size(), 2u);
  EXPECT_EQ(c->peers[1].role, PeerRole::kHelper);
  EXPECT_EQ(c->ca_path, "/etc/privauctiond/ca.pem");
  // Every commented-out key shows the default: uncommenting all of them changes nothing.
  std::ifstream in(PRIVAUCTION_SOURCE_DIR "/etc/privauctiond.conf");
  std::string text, line;
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0 && line.find(" = ") != std::string::npos &&
        line.find("[[") == std::string::npos && line.rfind("# ", 0) != 0) {
      line = line.substr(1);
    }
    text += line + "\n";
  }
  auto u = ParseConfig(text, "uncommented.conf");
  ASSERT_TRUE(u.ok()) << u.status().message();
  EXPECT_EQ(u->listen_host, c->listen_host);
  EXPECT_EQ(u->listen_port, c->listen_port);
  EXPECT_EQ(u->api.socket, c->api.socket);
  EXPECT_EQ(u->api.mode, c->api.mode);
  EXPECT_EQ(u->api.max_request_bytes, c->api.max_request_bytes);
  EXPECT_EQ(u->auction.value_bits, c->auction.value_bits);
  EXPECT_EQ(u->auction.kappa, c->auction.kappa);
  EXPECT_EQ(u->auction.max_tasks, c->auction.max_tasks);
  EXPECT_EQ(u->timeouts.receive, c->timeouts.receive);
  EXPECT_EQ(u->results.keep_count, c->results.keep_count);
  EXPECT_EQ(u->log_level, c->log_level);
}

TEST(ConfigTest, Defaults) {
  auto c = ParseConfig(Minimal(), "test.conf");
  ASSERT_TRUE(c.ok()) << c.status().message();
  const DaemonConfig d;
  EXPECT_EQ(c->path, "test.conf");
  EXPECT_EQ(c->listen_host, d.listen_host);
  EXPECT_EQ(c->listen_port, 7300);
  EXPECT_EQ(c->api.socket, "/run/privauctiond/api.sock");
  EXPECT_EQ(c->api.mode, 0660u);
  EXPECT_EQ(c->api.group, "");
  EXPECT_EQ(c->api.max_request_bytes, 65536u);
  EXPECT_EQ(c->api.max_clients, 64);
  EXPECT_EQ(c->auction.algorithm, privauction::AuctionAlgorithm::kBertsekas);
  EXPECT_EQ(c->auction.value_bits, 16);
  EXPECT_EQ(c->auction.value_range, ValueRange::kDerived);
  EXPECT_EQ(c->auction.kappa, 65);
  EXPECT_EQ(c->auction.fixed_iterations, 0);
  EXPECT_TRUE(c->auction.variants.automatic());  // the cost model chooses
  EXPECT_EQ(c->auction.prf, privauction::PrfKind::kChaCha20);  // robots without AES instructions
  EXPECT_EQ(c->auction.link.rtt_ms, 4.0);          // a Wi-Fi channel
  EXPECT_EQ(c->auction.link.mbit, 50.0);
  EXPECT_EQ(c->timeouts.submit, std::chrono::seconds(600));
  EXPECT_EQ(c->timeouts.dead_after, std::chrono::milliseconds(10000));
  EXPECT_EQ(c->timeouts.progress, std::chrono::milliseconds(300000));  // slow is not dead
  EXPECT_EQ(c->timeouts.receive, std::chrono::milliseconds(3600000));  // only a ceiling
  EXPECT_EQ(c->results.keep, std::chrono::seconds(3600));
  EXPECT_EQ(c->log_level, "info");
  ASSERT_EQ(c->peers.size(), 2u);
  EXPECT_EQ(c->peers[0].id, "robot-02");
  EXPECT_EQ(c->peers[0].role, PeerRole::kRobot);
  EXPECT_EQ(c->peers[0].host, "192.0.2.2");
  EXPECT_EQ(c->peers[0].port, 7300);
  EXPECT_EQ(c->peers[1].host, "2001:db8::1");
  EXPECT_EQ(c->peers[1].port, 7301);
}

TEST(ConfigTest, EveryKeyIsRead) {
  auto c = ParseConfig(Minimal("[api]\nsocket = \"/tmp/x.sock\"\ngroup = \"robots\"\n"
                               "mode = \"0640\"\nmax_request_bytes = 4096\nmax_clients = 3\n"
                               "[auction]\nalgorithm = \"paper\"\nvalue_bits = 20\nkappa = 48\n"
                               "value_range = \"ceiling\"\n"
                               "epsilon = 2\nmatch = \"schwartz-zippel\"\nsz_trials = 3\n"
                               "max_iterations = 500\nfixed_iterations = 100\nmax_tasks = 10\n"
                               "relay = \"king\"\nargmax = \"tournament\"\nsquares = \"direct\"\n"
                               "link_rtt_ms = 0.5\nlink_mbit = 1000\nprf = \"aes\"\n"
                               "[timeouts]\nsubmit_s = 5\nreceive_ms = 1000\nprogress_ms = 1500\n"
                               "dead_after_ms = 2000\nheartbeat_ms = 100\nhandshake_ms = 300\n"
                               "setup_ms = 400\n[results]\nkeep_s = 9\nkeep_count = 7\n"
                               "[log]\nlevel = \"debug\"\n"),
                       "t.conf");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->api.socket, "/tmp/x.sock");
  EXPECT_EQ(c->api.group, "robots");
  EXPECT_EQ(c->api.mode, 0640u);
  EXPECT_EQ(c->api.max_request_bytes, 4096u);
  EXPECT_EQ(c->api.max_clients, 3);
  EXPECT_EQ(c->auction.algorithm, privauction::AuctionAlgorithm::kPaper);
  EXPECT_EQ(c->auction.match, privauction::MatchTest::kSchwartzZippel);
  EXPECT_EQ(c->auction.value_bits, 20);
  EXPECT_EQ(c->auction.value_range, ValueRange::kCeiling);
  EXPECT_EQ(c->auction.kappa, 48);
  EXPECT_EQ(c->auction.epsilon, 2);
  EXPECT_EQ(c->auction.sz_trials, 3);
  EXPECT_EQ(c->auction.max_iterations, 500);
  EXPECT_EQ(c->auction.fixed_iterations, 100);
  EXPECT_EQ(c->auction.max_tasks, 10);
  EXPECT_EQ(c->auction.variants.relay, privauction::Relay::kKing);
  EXPECT_EQ(c->auction.variants.argmax, privauction::ArgmaxMethod::kTournament);
  EXPECT_EQ(c->auction.variants.squares, privauction::SquareOpening::kDirect);
  EXPECT_EQ(c->auction.prf, privauction::PrfKind::kAes128);
  EXPECT_EQ(c->auction.link.rtt_ms, 0.5);
  EXPECT_EQ(c->auction.link.mbit, 1000.0);
  EXPECT_EQ(c->timeouts.submit, std::chrono::seconds(5));
  EXPECT_EQ(c->timeouts.receive, std::chrono::milliseconds(1000));
  EXPECT_EQ(c->timeouts.progress, std::chrono::milliseconds(1500));
  EXPECT_EQ(c->timeouts.dead_after, std::chrono::milliseconds(2000));
  EXPECT_EQ(c->timeouts.heartbeat, std::chrono::milliseconds(100));
  EXPECT_EQ(c->timeouts.handshake, std::chrono::milliseconds(300));
  EXPECT_EQ(c->timeouts.setup, std::chrono::milliseconds(400));
  EXPECT_EQ(c->results.keep, std::chrono::seconds(9));
  EXPECT_EQ(c->results.keep_count, 7);
  EXPECT_EQ(c->log_level, "debug");

  const privauction::AuctionParams p = AuctionParamsFor(c->auction);
  EXPECT_EQ(p.algorithm, privauction::AuctionAlgorithm::kPaper);
  EXPECT_EQ(p.ell, 20);
  EXPECT_EQ(p.kappa, 48);
  EXPECT_EQ(p.epsilon, 2);
  EXPECT_EQ(p.match, privauction::MatchTest::kSchwartzZippel);
  EXPECT_EQ(p.sz_trials, 3);
  EXPECT_EQ(p.max_iterations, 500);
  EXPECT_EQ(p.fixed_iterations, 100);
  EXPECT_FALSE(p.test_hooks.reveal_perturbation);
  EXPECT_FALSE(p.test_hooks.noise_sink);
  EXPECT_FALSE(p.test_hooks.allow_small_kappa);
}

TEST(ConfigTest, SyntaxErrorNamesLine) {
  EXPECT_ERROR(Minimal("[api]\nmax_clients = = 3\n"), "test.conf:15: syntax error");
}

TEST(ConfigTest, UnknownKeysAndSections) {
  EXPECT_ERROR(Minimal("[api]\nsockett = \"/x\"\n"), "test.conf:15: api.sockett: unknown key");
  EXPECT_ERROR(Minimal("[bogus]\nx = 1\n"), "test.conf:14: bogus: unknown section or key");
  EXPECT_ERROR(Minimal("[auction.sub]\nx = 1\n"), "auction.sub: unknown key");
  EXPECT_ERROR("top = 1\n" + Minimal(), "test.conf:1: top: unknown section or key");
  EXPECT_ERROR(Minimal("[[peers]]\nid = \"robot-03\"\naddress = \"h:1\"\nport = 3\n"),
               "test.conf:17: peers[2].port: unknown key");
}

TEST(ConfigTest, WrongTypes) {
  EXPECT_ERROR(Minimal("[api]\nmax_clients = \"3\"\n"),
               "test.conf:15: api.max_clients: must be an integer");
  EXPECT_ERROR(Minimal("[auction]\nvalue_bits = 16.0\n"),
               "test.conf:15: auction.value_bits: must be an integer");
  EXPECT_ERROR(Minimal("[api]\nmode = 0o660\n"), "test.conf:15: api.mode: must be a string");
  EXPECT_ERROR(Minimal("[log]\nlevel = 3\n"), "test.conf:15: log.level: must be a string");
  EXPECT_ERROR("api = 3\n" + Minimal(), "test.conf:1: api: must be a table");
  EXPECT_ERROR("peers = 3\n[peer]\nid = \"r1\"\n", "test.conf:1: peers: must be an array of tables");
}

TEST(ConfigTest, MissingRequiredKeys) {
  EXPECT_ERROR("[tls]\nca = \"a\"\ncertificate = \"b\"\nkey = \"c\"\n", "test.conf: peer.id: required");
  EXPECT_ERROR("[peer]\nrole = \"robot\"\n", "test.conf:1: peer.id: required");
  const std::string e = ErrorOf("[peer]\nid = \"robot-01\"\n[tls]\nca = \"a\"\n");
  EXPECT_NE(e.find("test.conf:3: tls.certificate: required"), std::string::npos) << e;
  EXPECT_NE(e.find("test.conf:3: tls.key: required"), std::string::npos) << e;
  EXPECT_ERROR(Minimal("[[peers]]\nid = \"robot-09\"\n"), "test.conf:14: peers[2].address: required");
  EXPECT_ERROR(Minimal("[[peers]]\naddress = \"h:9\"\n"), "test.conf:14: peers[2].id: required");
}

TEST(ConfigTest, BadValues) {
  EXPECT_ERROR(Minimal("[auction]\nvalue_bits = 41\n"),
               "test.conf:15: auction.value_bits: must be in [2, 40], got 41");
  EXPECT_ERROR(Minimal("[auction]\nvalue_bits = 1\n"), "auction.value_bits: must be in [2, 40]");
  EXPECT_ERROR(Minimal("[auction]\nkappa = 39\n"), "test.conf:15: auction.kappa: must be in [40, 80]");
  EXPECT_ERROR(Minimal("[auction]\nkappa = 81\n"), "auction.kappa: must be in [40, 80]");
  EXPECT_ERROR(Minimal("[timeouts]\nprogress_ms = 999\n"),
               "timeouts.progress_ms: must be in [1000, 86400000]");
  EXPECT_ERROR(Minimal("[auction]\nalgorithm = \"greedy\"\n"),
               "test.conf:15: auction.algorithm: must be one of bertsekas | paper");
  EXPECT_ERROR(Minimal("[auction]\nmatch = \"fast\"\n"), "auction.match: must be one of");
  EXPECT_ERROR(Minimal("[auction]\nepsilon = 0\n"), "auction.epsilon: must be in");
  EXPECT_ERROR(Minimal("[auction]\nmax_tasks = 0\n"), "auction.max_tasks: must be in");
  EXPECT_ERROR(Minimal("[auction]\nrelay = \"fast\"\n"),
               "test.conf:15: auction.relay: must be one of auto | all-to-all | king, got \"fast\"");
  EXPECT_ERROR(Minimal("[auction]\nargmax = \"sort\"\n"),
               "auction.argmax: must be one of auto | all-pairs | tournament");
  EXPECT_ERROR(Minimal("[auction]\nsquares = 1\n"), "auction.squares: must be a string");
  EXPECT_ERROR(Minimal("[auction]\nprf = \"des\"\n"), "auction.prf: must be one of");
  EXPECT_ERROR(Minimal("[auction]\nvalue_range = \"tight\"\n"),
               "auction.value_range: must be one of derived | ceiling, got \"tight\"");
  EXPECT_ERROR(Minimal("[auction]\nprf = 1\n"), "auction.prf: must be a string");
  // Two robots: a quorum below the majority (2) could split the fleet, above 2 never starts.
  EXPECT_ERROR(Minimal("[auction]\nquorum = 1\n"),
               "auction.quorum: is 1; with 2 registered robots it must be 0 (a strict majority, "
               "2) or 2..2");
  EXPECT_ERROR(Minimal("[auction]\nquorum = 3\n"), "auction.quorum: is 3");
  EXPECT_ERROR(Minimal("[auction]\ngather_ms = -1\n"), "auction.gather_ms: must be in");
  EXPECT_ERROR(Minimal("[auction]\nlink_mbit = 0\n"),
               "auction.link_mbit: must be in [0.001, 1e+06], got 0");
  EXPECT_ERROR(Minimal("[auction]\nlink_rtt_ms = -1.5\n"),
               "auction.link_rtt_ms: must be in [0, 10000], got -1.5");
  EXPECT_ERROR(Minimal("[auction]\nlink_rtt_ms = \"4\"\n"), "auction.link_rtt_ms: must be a number");
  EXPECT_ERROR(Minimal("[auction]\nlink_mbit = nan\n"), "auction.link_mbit: must be in");
  EXPECT_ERROR(Minimal("[api]\nmode = \"0666\"\n"), "test.conf:15: api.mode: must not grant access to others");
  EXPECT_ERROR(Minimal("[api]\nmode = \"rw\"\n"), "api.mode: must be an octal string");
  EXPECT_ERROR(Minimal("[api]\nmode = \"4660\"\n"), "api.mode: must be at most");
  EXPECT_ERROR(Minimal("[api]\nsocket = \"api.sock\"\n"), "api.socket: must be an absolute path");
  EXPECT_ERROR(Minimal("[api]\nsocket = \"/" + std::string(120, 'a') + "\"\n"),
               "api.socket: a Unix socket path may have at most 107 bytes");
  EXPECT_ERROR(Minimal("[api]\nmax_clients = 0\n"), "api.max_clients: must be in [1, 4096]");
  EXPECT_ERROR(Minimal("[timeouts]\nheartbeat_ms = 20000\n"),
               "test.conf:15: timeouts.heartbeat_ms: heartbeat_ms (20000) must be less than "
               "dead_after_ms (10000)");
  EXPECT_ERROR(Minimal("[timeouts]\nsubmit_s = -1\n"), "timeouts.submit_s: must be in");
  EXPECT_ERROR(Minimal("[results]\nkeep_count = 0\n"), "results.keep_count: must be in");
  EXPECT_ERROR(Minimal("[log]\nlevel = \"verbose\"\n"), "test.conf:15: log.level: must be one of");
}

TEST(ConfigTest, PeerIdsAndAddresses) {
  EXPECT_ERROR("[peer]\nid = \"Robot_A\"\n", "test.conf:2: peer.id: peer id 'Robot_A' may contain only");
  EXPECT_ERROR(Minimal("[[peers]]\nid = \"robot-02\"\naddress = \"h:1\"\n"),
               "test.conf:15: peers[2].id: duplicate peer id \"robot-02\" (first at line 8)");
  EXPECT_ERROR(Minimal("[[peers]]\nid = \"robot-01\"\naddress = \"h:1\"\n"),
               "test.conf:15: peers[2].id: \"robot-01\" is this peer");
  EXPECT_ERROR(Minimal("[[peers]]\nid = \"r3\"\naddress = \"h\"\n"),
               "test.conf:16: peers[2].address: must be \"host:port\"");
  EXPECT_ERROR(Minimal("[[peers]]\nid = \"r3\"\naddress = \"h:70000\"\n"),
               "peers[2].address: port must be a number in [1, 65535]");
  EXPECT_ERROR(Minimal("[[peers]]\nid = \"r3\"\naddress = \"h:0\"\n"), "port must be a number");
  EXPECT_ERROR(Minimal("[[peers]]\nid = \"r3\"\naddress = \"::1:80\"\n"),
               "write an IPv6 address as [address]:port");
  EXPECT_ERROR(Minimal("[[peers]]\nid = \"r3\"\naddress = \"a b:80\"\n"), "may contain only letters");
  EXPECT_ERROR(Minimal("[[peers]]\nid = \"r3\"\nrole = \"boss\"\naddress = \"h:1\"\n"),
               "test.conf:16: peers[2].role: must be one of robot | helper");
}

TEST(ConfigTest, ListenAddress) {
  std::string text = Minimal();
  text.insert(text.find("[tls]"), "listen = \"127.0.0.1:7400\"\n");
  auto c = ParseConfig(text, "t.conf");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->listen_host, "127.0.0.1");
  EXPECT_EQ(c->listen_port, 7400);
  text = Minimal();
  text.insert(text.find("[tls]"), "listen = \"7400\"\n");
  EXPECT_ERROR(text, "test.conf:3: peer.listen: must be \"host:port\"");
}

TEST(ConfigTest, TooSmallFleetSaysAddAHelper) {
  const std::string two = "[peer]\nid = \"robot-01\"\n[tls]\nca = \"a\"\ncertificate = \"b\"\n"
                          "key = \"c\"\n[[peers]]\nid = \"robot-02\"\naddress = \"h:1\"\n";
  EXPECT_ERROR(two, "test.conf:7: peers: the fleet has 2 peers in total");
  EXPECT_ERROR(two, "add a helper peer");
  const std::string one = "[peer]\nid = \"robot-01\"\n[tls]\nca = \"a\"\ncertificate = \"b\"\n"
                          "key = \"c\"\n";
  EXPECT_ERROR(one, "test.conf:1: peers: the fleet has 1 peer in total");
  std::string helpers = Minimal();
  helpers.replace(helpers.find("id = \"robot-01\"\n"), 16, "id = \"robot-01\"\nrole = \"helper\"\n");
  helpers.replace(helpers.find("id = \"robot-02\"\n"), 16, "id = \"robot-02\"\nrole = \"helper\"\n");
  EXPECT_ERROR(helpers, "the fleet has no robot");
}

// A [[peers]] entry with an error of its own is not counted as missing: no "add a helper" hint
// for a fleet of three whose one id is bad (issue 26).
TEST(ConfigTest, ABadPeerEntryGetsNoFleetSizeHint) {
  std::string bad_id = Minimal();
  bad_id.replace(bad_id.find("id = \"helper-01\""), 16, "id = \"helper_01\"");
  EXPECT_ERROR(bad_id, "test.conf:11: peers[1].id: peer id 'helper_01' may contain only");
  EXPECT_EQ(ErrorOf(bad_id).find("the fleet has"), std::string::npos) << ErrorOf(bad_id);
  const std::string duplicate = Minimal("[[peers]]\nid = \"robot-02\"\naddress = \"h:1\"\n");
  EXPECT_EQ(ErrorOf(duplicate).find("the fleet has"), std::string::npos);
  const std::string not_tables = "peers = 3\n[peer]\nid = \"robot-01\"\n";
  EXPECT_EQ(ErrorOf(not_tables).find("the fleet has"), std::string::npos);
}

TEST(ConfigTest, Committee) {
  const std::string four = Minimal("[[peers]]\nid = \"robot-03\"\naddress = \"h:1\"\n");
  auto c = ParseConfig(four + "[auction]\ncommittee = [\"helper-01\", \"robot-01\", \"robot-02\"]\n",
                       "t.conf");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->auction.committee,
            (std::vector<std::string>{"helper-01", "robot-01", "robot-02"}));
  EXPECT_TRUE(UnlinkedPeers(*c).empty());  // robot-01 is a member: links to everyone
  // robot-01 as a client (not in the committee) keeps no link with the other client robot-03.
  auto five = ParseConfig(
      Minimal("[[peers]]\nid = \"robot-03\"\naddress = \"h:1\"\n[[peers]]\nid = \"robot-04\"\n"
              "address = \"h:2\"\n[auction]\ncommittee = [\"helper-01\", \"robot-02\", "
              "\"robot-04\"]\n"),
      "t.conf");
  ASSERT_TRUE(five.ok()) << five.status().message();
  EXPECT_EQ(UnlinkedPeers(*five), std::vector<std::string>{"robot-03"});
  EXPECT_ERROR(four + "[auction]\ncommittee = [\"helper-01\", \"robot-01\"]\n",
               "test.conf:18: auction.committee: a committee needs at least 3 members");
  EXPECT_ERROR(four + "[auction]\ncommittee = [\"helper-01\", \"robot-01\", \"robot-09\"]\n",
               "auction.committee: \"robot-09\" is neither this peer nor one of [[peers]]");
  EXPECT_ERROR(four + "[auction]\ncommittee = [\"helper-01\", \"robot-01\", \"robot-01\"]\n",
               "auction.committee: \"robot-01\" is named twice");
  EXPECT_ERROR(four + "[auction]\ncommittee = \"helper-01\"\n",
               "auction.committee: must be an array of peer ids");
  EXPECT_ERROR(four + "[auction]\ncommittee = [1, 2, 3]\n",
               "auction.committee: must be an array of peer ids");
}

TEST(ConfigTest, Security) {
  auto semi = ParseConfig(Minimal(), "t.conf");
  ASSERT_TRUE(semi.ok()) << semi.status().message();
  EXPECT_EQ(semi->auction.security, privauction::Security::kSemiHonest);  // the default
  auto mal = ParseConfig(Minimal("[auction]\nsecurity = \"malicious\"\n"), "t.conf");
  ASSERT_TRUE(mal.ok()) << mal.status().message();
  EXPECT_EQ(mal->auction.security, privauction::Security::kMalicious);
  EXPECT_ERROR(Minimal("[auction]\nsecurity = \"paranoid\"\n"), "auction.security: must be one of");
  // Both relays are covered (the king's second hop is checked).
  EXPECT_TRUE(ParseConfig(Minimal("[auction]\nsecurity = \"malicious\"\nrelay = \"king\"\n"),
                          "t.conf")
                  .ok());
  EXPECT_TRUE(ParseConfig(Minimal("[auction]\nsecurity = \"malicious\"\nalgorithm = \"paper\"\n"),
                          "t.conf")
                  .ok());
  // So is the Schwartz-Zippel match test (its products are verified like every other).
  EXPECT_TRUE(ParseConfig(Minimal("[auction]\nsecurity = \"malicious\"\nalgorithm = \"paper\"\n"
                                  "match = \"schwartz-zippel\"\n"),
                          "t.conf")
                  .ok());
  // Committee mode is covered (the clients' rows are checked, the clients check their outputs).
  EXPECT_TRUE(ParseConfig(Minimal("[auction]\nsecurity = \"malicious\"\n"
                                  "committee = [\"helper-01\", \"robot-01\", \"robot-02\"]\n"),
                          "t.conf")
                  .ok());
  std::string thirteen = Minimal();
  for (int k = 3; k <= 12; ++k) {
    thirteen += "[[peers]]\nid = \"robot-" + std::string(k < 10 ? "0" : "") + std::to_string(k) +
                "\"\naddress = \"h:" + std::to_string(k) + "\"\n";
  }
  EXPECT_TRUE(ParseConfig(thirteen, "t.conf").ok());
  // Past 12 computing peers the engine's randomness is interactive, which malicious mode
  // verifies too (engine revision 10).
  EXPECT_TRUE(ParseConfig(thirteen + "[auction]\nsecurity = \"malicious\"\n", "t.conf").ok());
}

TEST(ConfigTest, AllErrorsAreReported) {
  const std::string e = ErrorOf(Minimal("[auction]\nvalue_bits = 99\nkappa = 1\n[log]\nlevel = \"x\"\n"));
  EXPECT_NE(e.find("test.conf:15: auction.value_bits"), std::string::npos) << e;
  EXPECT_NE(e.find("test.conf:16: auction.kappa"), std::string::npos) << e;
  EXPECT_NE(e.find("test.conf:18: log.level"), std::string::npos) << e;
}

TEST(ConfigTest, LoadConfigNamesUnreadableFile) {
  auto c = LoadConfig("/nonexistent/privauctiond.conf");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("/nonexistent/privauctiond.conf"), std::string::npos);
}

TEST(ConfigTest, RoleNames) {
  EXPECT_STREQ(PeerRoleName(PeerRole::kRobot), "robot");
  EXPECT_STREQ(PeerRoleName(PeerRole::kHelper), "helper");
}

}  // namespace
}  // namespace privauctiond
