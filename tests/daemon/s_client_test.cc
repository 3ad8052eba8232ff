// The mesh's TLS policy seen from outside: `openssl s_client` (a separate process, a TLS stack
// the mesh did not configure) connects to a loopback fleet member with good and bad
// credentials. The refusals are checked on the server's side (its log), because a TLS 1.3
// client whose certificate is rejected still completes its own handshake.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "privauction/testkit/captured_log.h"
#include "privauction/testkit/loopback_fleet.h"

namespace privauctiond::net {
namespace {

using namespace privauction::testkit;  // throwaway PKI, relays, log capture

namespace fs = std::filesystem;

class SClientTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(std::system("command -v openssl >/dev/null 2>&1"), 0)
        << "openssl(1) is needed (scripts/test installs it)";
    char tmpl[] = "/tmp/privauction-sclient-XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    LoopbackFleetOptions o;
    o.parties = 2;
    o.log = log_.logger;
    auto fleet = LoopbackFleet::Start(o);
    ASSERT_TRUE(fleet.ok()) << fleet.status().ToString();
    fleet_ = std::move(fleet).value();
    // The outside client plays p00 (and impostors); the real p00 is gone.
    fleet_->Kill(0);
    ASSERT_TRUE(fleet_->pki().WriteFleet(dir_ + "/fleet", {"p00", "p01", "p07"}).ok());
    auto other = TestPki::Create("another fleet");
    ASSERT_TRUE(other.ok());
    ASSERT_TRUE(other->WriteFleet(dir_ + "/other", {"p00"}).ok());
  }
  void TearDown() override {
    fleet_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Runs s_client against party 1 with `args`; returns what it printed.
  std::string SClient(const std::string& args) {
    const std::string cmd = "timeout 20 openssl s_client -connect 127.0.0.1:" +
                            std::to_string(fleet_->mesh(1).listen_port()) + " " + args +
                            " </dev/null 2>&1";
    std::string out;
    FILE* p = popen(cmd.c_str(), "r");
    if (p == nullptr) return out;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof(buf), p)) > 0) out.append(buf, n);
    pclose(p);
    return out;
  }

  bool Logged(const std::vector<std::string>& needles, int ms = 5000) {
    return log_.WaitFor(needles, ms);
  }
  std::string Log() { return log_.Dump(); }

  std::string dir_;
  CapturedLog log_;
  std::unique_ptr<LoopbackFleet> fleet_;
};

TEST_F(SClientTest, GenuineCertificateIsAcceptedAtTheTlsLayer) {
  // The positive control: a fleet certificate passes TLS and identity; the link then waits for
  // the hello that s_client never sends, so no certificate refusal may be logged.
  const std::string out = SClient("-tls1_3 -cert " + dir_ + "/fleet/p00.pem -key " + dir_ +
                                  "/fleet/p00.key -CAfile " + dir_ + "/fleet/ca.pem -brief");
  EXPECT_NE(out.find("TLSv1.3"), std::string::npos) << out;
  EXPECT_NE(out.find("Verification: OK"), std::string::npos) << out;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_FALSE(Logged({"refused", "certificate"}, 100)) << Log();
}

TEST_F(SClientTest, Tls12IsRefused) {
  const std::string out = SClient("-tls1_2 -cert " + dir_ + "/fleet/p00.pem -key " + dir_ +
                                  "/fleet/p00.key");
  EXPECT_NE(out.find("Cipher is (NONE)"), std::string::npos) << out;  // no session was made
  EXPECT_TRUE(Logged({"connection from 127.0.0.1", "refused", "unsupported protocol"})) << Log();
}

TEST_F(SClientTest, NoCertificateIsRefused) {
  SClient("-tls1_3");
  EXPECT_TRUE(Logged({"connection from 127.0.0.1", "refused", "TLS handshake failed",
                      "certificate"}))
      << Log();
}

TEST_F(SClientTest, OtherCaIsRefused) {
  SClient("-tls1_3 -cert " + dir_ + "/other/p00.pem -key " + dir_ + "/other/p00.key");
  EXPECT_TRUE(Logged({"refused", "certificate verify failed"})) << Log();
}

TEST_F(SClientTest, NameOutsideTheFleetIsRefused) {
  SClient("-tls1_3 -cert " + dir_ + "/fleet/p07.pem -key " + dir_ + "/fleet/p07.key");
  EXPECT_TRUE(Logged({"refused", "certificate names no peer of this fleet (its DNS names: p07)"}))
      << Log();
}

TEST_F(SClientTest, TheListenersOwnNameIsRefused) {
  // Another peer's name: p01's own certificate presented back to p01.
  SClient("-tls1_3 -cert " + dir_ + "/fleet/p01.pem -key " + dir_ + "/fleet/p01.key");
  EXPECT_TRUE(Logged({"refused", "certificate names this peer itself ('p01')"}))
      << Log();
}

}  // namespace
}  // namespace privauctiond::net
