// Issue 23: the [api] limits and deadlines, and the handshake deadline the daemon uses (the
// documented 5 s; it was 10 s in the daemon while doc/threat-model.md and doc/wire-format.md
// said 5 s).
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "privauctiond/config.h"
#include "privauctiond/net/peer_link.h"

namespace privauctiond {
namespace {

using std::chrono::milliseconds;

std::string Minimal(const std::string& extra = "") {
  return "[peer]\nid = \"robot-01\"\n"
         "[tls]\nca = \"/c.pem\"\ncertificate = \"/r.pem\"\nkey = \"/r.key\"\n"
         "[[peers]]\nid = \"robot-02\"\naddress = \"192.0.2.2:7300\"\n"
         "[[peers]]\nid = \"helper-01\"\nrole = \"helper\"\naddress = \"192.0.2.3:7300\"\n" +
         extra;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ConfigLimitsTest, HandshakeDeadlineDefaultIsTheDocumentedFiveSeconds) {
  auto c = ParseConfig(Minimal(), "test.conf");
  ASSERT_TRUE(c.ok()) << c.status().message();
  // main.cc passes timeouts.handshake to the mesh as LinkTiming::handshake_timeout.
  EXPECT_EQ(c->timeouts.handshake, milliseconds(5000));
  EXPECT_EQ(c->timeouts.handshake, net::LinkTiming{}.handshake_timeout);
  EXPECT_EQ(DaemonConfig{}.timeouts.handshake, milliseconds(5000));
  // ... and what the documents say.
  const std::string src = PRIVAUCTION_SOURCE_DIR;
  EXPECT_NE(Slurp(src + "/etc/privauctiond.conf").find("#handshake_ms = 5000\n"),
            std::string::npos);
  EXPECT_NE(Slurp(src + "/doc/threat-model.md").find("the handshake deadline (5 s)"),
            std::string::npos);
  EXPECT_NE(Slurp(src + "/doc/wire-format.md").find("not finished within 5000 ms"),
            std::string::npos);
  EXPECT_NE(Slurp(src + "/doc/daemon.md").find("| `timeouts.handshake_ms` | integer | 5000 |"),
            std::string::npos);
}

TEST(ConfigLimitsTest, ApiLimitDefaults) {
  auto c = ParseConfig(Minimal(), "test.conf");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->api.max_clients_per_uid, 0);
  EXPECT_EQ(c->api.PerUidCap(), 32);  // half of the 64
  EXPECT_EQ(c->api.line_timeout, milliseconds(5000));
  EXPECT_EQ(c->api.idle_timeout, milliseconds(60000));
  EXPECT_EQ(c->api.refusal_log_interval, milliseconds(10000));
}

TEST(ConfigLimitsTest, ApiLimitKeysAreRead) {
  auto c = ParseConfig(Minimal("[api]\nmax_clients = 10\nmax_clients_per_uid = 3\n"
                               "line_timeout_ms = 250\nidle_timeout_ms = 2000\n"
                               "refusal_log_interval_ms = 60000\n"),
                       "test.conf");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->api.PerUidCap(), 3);
  EXPECT_EQ(c->api.line_timeout, milliseconds(250));
  EXPECT_EQ(c->api.idle_timeout, milliseconds(2000));
  EXPECT_EQ(c->api.refusal_log_interval, milliseconds(60000));
}

TEST(ConfigLimitsTest, ApiLimitRanges) {
  for (const char* bad : {"line_timeout_ms = 10", "idle_timeout_ms = 0", "max_clients_per_uid = -1",
                          "refusal_log_interval_ms = 5"}) {
    auto c = ParseConfig(Minimal(std::string("[api]\n") + bad + "\n"), "test.conf");
    ASSERT_FALSE(c.ok()) << bad;
    const std::string key = std::string(bad).substr(0, std::string(bad).find(' '));
    EXPECT_NE(c.status().message().find("test.conf:15: api." + key + ": must be in ["),
              std::string::npos)
        << c.status().message();
  }
}

}  // namespace
}  // namespace privauctiond
