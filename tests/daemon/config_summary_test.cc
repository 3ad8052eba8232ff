// What a SIGHUP reload reports as not applied (RestartOnlyChanges): every key that only a
// restart applies, the [api] limits and deadlines of issue 23 among them (a reload that changed
// them said nothing, and the running server kept the old values).
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "privauctiond/config.h"
#include "privauctiond/config_summary.h"

namespace privauctiond {
namespace {

DaemonConfig Parse(const std::string& extra = "") {
  const std::string text =
      "[peer]\nid = \"robot-01\"\n"
      "[tls]\nca = \"/c.pem\"\ncertificate = \"/r.pem\"\nkey = \"/r.key\"\n"
      "[[peers]]\nid = \"robot-02\"\naddress = \"192.0.2.2:7300\"\n"
      "[[peers]]\nid = \"helper-01\"\nrole = \"helper\"\naddress = \"192.0.2.3:7300\"\n" +
      extra;
  auto c = ParseConfig(text, "test.conf");
  EXPECT_TRUE(c.ok()) << extra << ": " << c.status().message();
  return c.ok() ? *c : DaemonConfig{};
}

struct Change {
  std::string extra;     // what the reloaded file adds to the running one
  std::string reported;  // RestartOnlyChanges
};

TEST(ConfigSummaryTest, ApiKeysNeedARestart) {
  const DaemonConfig running = Parse();
  const std::vector<Change> changes = {
      {"[api]\nline_timeout_ms = 2000\n", "[api]"},
      {"[api]\nidle_timeout_ms = 5000\n", "[api]"},
      {"[api]\nmax_clients_per_uid = 3\n", "[api]"},
      {"[api]\nrefusal_log_interval_ms = 2000\n", "[api]"},
      {"[api]\nmax_clients = 8\n", "[api]"},
      {"[api]\nmax_request_bytes = 2048\n", "[api]"},
      {"[api]\nsocket = \"/run/other.sock\"\n", "[api]"},
  };
  for (const Change& c : changes) {
    EXPECT_EQ(RestartOnlyChanges(running, Parse(c.extra)), c.reported) << c.extra;
  }
}

TEST(ConfigSummaryTest, AuctionKeysAndLinkTimingsNeedARestart) {
  const DaemonConfig running = Parse();
  const std::string link_timings = "[timeouts] dead_after_ms, heartbeat_ms, handshake_ms";
  const std::vector<Change> changes = {
      {"[auction]\nvalue_bits = 20\n", "[auction]"},
      {"[auction]\nrelay = \"king\"\n", "[auction]"},
      {"[auction]\nargmax = \"tournament\"\n", "[auction]"},
      {"[auction]\nsquares = \"direct\"\n", "[auction]"},
      {"[auction]\nprf = \"aes\"\n", "[auction]"},
      // Session 26: a reload that changed the security mode said nothing (and kept the old one).
      {"[auction]\nsecurity = \"malicious\"\n", "[auction]"},
      {"[auction]\nalgorithm = \"paper\"\n", "[auction]"},
      {"[auction]\nmax_tasks = 10\n", "[auction]"},
      {"[auction]\nquorum = 2\n", "[auction]"},
      {"[auction]\ngather_ms = 1000\n", "[auction]"},
      {"[auction]\nfixed_iterations = 40\n", "[auction]"},
      {"[auction]\nlink_rtt_ms = 20\n", "[auction]"},
      {"[auction]\nlink_mbit = 5\n", "[auction]"},
      {"[auction]\ncommittee = [\"robot-01\", \"robot-02\", \"helper-01\"]\n", "[auction]"},
      // The mesh's links took these at start (LinkTiming).
      {"[timeouts]\ndead_after_ms = 20000\n", link_timings},
      {"[timeouts]\nheartbeat_ms = 500\n", link_timings},
      {"[timeouts]\nhandshake_ms = 2000\n", link_timings},
      {"[api]\nidle_timeout_ms = 5000\n[auction]\nkappa = 70\n[results]\nkeep_count = 3\n",
       "[api], [auction], [results]"},
  };
  for (const Change& c : changes) {
    EXPECT_EQ(RestartOnlyChanges(running, Parse(c.extra)), c.reported) << c.extra;
  }
}

TEST(ConfigSummaryTest, WhatAReloadAppliesIsNotReported) {
  const DaemonConfig running = Parse();
  const std::vector<std::string> applied = {
      "", "[log]\nlevel = \"debug\"\n", "[timeouts]\nsubmit_s = 60\n",
      "[timeouts]\nreceive_ms = 60000\n", "[timeouts]\nprogress_ms = 60000\n",
      "[timeouts]\nsetup_ms = 5000\n"};
  for (const std::string& extra : applied) {
    EXPECT_EQ(RestartOnlyChanges(running, Parse(extra)), "") << extra;
  }
}

// Past 12 computing peers malicious mode has no PRSS and costs 4 to 5 times the bytes: the
// journal says so at start-up, and what is cheaper; not at 12, not in semi-honest mode, not
// with a committee of at most 12.
TEST(ConfigSummaryTest, MaliciousModePastTwelveComputingPeersIsExplained) {
  auto fleet = [](int robots, const std::string& auction) {
    std::string text = "[peer]\nid = \"robot-01\"\n"
                       "[tls]\nca = \"/c.pem\"\ncertificate = \"/r.pem\"\nkey = \"/r.key\"\n";
    for (int i = 2; i <= robots; ++i) {
      text += "[[peers]]\nid = \"robot-" + std::string(i < 10 ? "0" : "") + std::to_string(i) +
              "\"\naddress = \"192.0.2." + std::to_string(i) + ":7300\"\n";
    }
    auto c = ParseConfig(text + "[auction]\n" + auction, "test.conf");
    EXPECT_TRUE(c.ok()) << c.status().message();
    return c.ok() ? *c : DaemonConfig{};
  };
  const std::string note = SecurityCostNote(fleet(13, "security = \"malicious\"\n"));
  EXPECT_NE(note.find("13 computing peers: past 12 there is no PRSS"), std::string::npos) << note;
  EXPECT_NE(note.find("kappa + 1 = 66"), std::string::npos) << note;
  EXPECT_NE(note.find("[auction] committee"), std::string::npos) << note;
  EXPECT_EQ(SecurityCostNote(fleet(12, "security = \"malicious\"\n")), "");
  EXPECT_EQ(SecurityCostNote(fleet(13, "security = \"semi-honest\"\n")), "");
  EXPECT_EQ(SecurityCostNote(fleet(13, "security = \"malicious\"\n"
                                       "committee = [\"robot-01\", \"robot-02\", \"robot-03\"]\n")),
            "");
}

}  // namespace
}  // namespace privauctiond
