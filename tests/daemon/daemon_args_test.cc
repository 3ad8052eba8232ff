// privauctiond's command line (CLI11) and --check against a throwaway PKI.
#include "privauctiond/daemon_args.h"
#include "privauctiond/setup_check.h"

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <grp.h>
#include <gtest/gtest.h>
#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include "privauction/testkit/pki.h"

namespace privauctiond {
namespace {

std::variant<DaemonArgs, DaemonArgsExit> Parse(std::vector<const char*> args) {
  args.insert(args.begin(), "privauctiond");
  return ParseDaemonArgs(static_cast<int>(args.size()), args.data(), "1.2.3");
}

TEST(DaemonArgsTest, Defaults) {
  auto r = Parse({});
  ASSERT_TRUE(std::holds_alternative<DaemonArgs>(r));
  EXPECT_EQ(std::get<DaemonArgs>(r).config_path, "/etc/privauctiond/privauctiond.conf");
  EXPECT_FALSE(std::get<DaemonArgs>(r).check);
}

TEST(DaemonArgsTest, ConfigAndCheck) {
  auto r = Parse({"--config", "/tmp/x.conf", "--check"});
  ASSERT_TRUE(std::holds_alternative<DaemonArgs>(r));
  EXPECT_EQ(std::get<DaemonArgs>(r).config_path, "/tmp/x.conf");
  EXPECT_TRUE(std::get<DaemonArgs>(r).check);
  r = Parse({"-c", "/tmp/y.conf"});
  EXPECT_EQ(std::get<DaemonArgs>(r).config_path, "/tmp/y.conf");
}

TEST(DaemonArgsTest, HelpAndVersionExitZero) {
  auto r = Parse({"--help"});
  ASSERT_TRUE(std::holds_alternative<DaemonArgsExit>(r));
  EXPECT_EQ(std::get<DaemonArgsExit>(r).code, 0);
  EXPECT_NE(std::get<DaemonArgsExit>(r).out.find("--config"), std::string::npos);
  EXPECT_NE(std::get<DaemonArgsExit>(r).out.find("--check"), std::string::npos);
  r = Parse({"--version"});
  ASSERT_TRUE(std::holds_alternative<DaemonArgsExit>(r));
  EXPECT_EQ(std::get<DaemonArgsExit>(r).code, 0);
  EXPECT_EQ(std::get<DaemonArgsExit>(r).out, "privauctiond 1.2.3\n");
}

TEST(DaemonArgsTest, Version) { EXPECT_STREQ(PrivauctiondVersion(), "0.1.0"); }

TEST(DaemonArgsTest, UsageErrorsExitTwoWithTheReason) {
  auto r = Parse({"--bogus"});
  ASSERT_TRUE(std::holds_alternative<DaemonArgsExit>(r));
  EXPECT_EQ(std::get<DaemonArgsExit>(r).code, 2);
  EXPECT_NE(std::get<DaemonArgsExit>(r).err.find("--bogus"), std::string::npos)
      << std::get<DaemonArgsExit>(r).err;
  r = Parse({"--config"});
  ASSERT_TRUE(std::holds_alternative<DaemonArgsExit>(r));
  EXPECT_EQ(std::get<DaemonArgsExit>(r).code, 2);
  EXPECT_NE(std::get<DaemonArgsExit>(r).err.find("config"), std::string::npos)
      << std::get<DaemonArgsExit>(r).err;
  r = Parse({"stray"});
  EXPECT_EQ(std::get<DaemonArgsExit>(r).code, 2);
}

class CheckSetupTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/privauctiond-check-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    auto pki = privauction::testkit::TestPki::Create("test-fleet-ca");
    ASSERT_TRUE(pki.ok());
    pki_ = std::make_unique<privauction::testkit::TestPki>(std::move(pki).value());
    ASSERT_TRUE(pki_->WriteFleet(dir_, {"robot-01", "robot-02"}).ok());
    config_.self_id = "robot-01";
    config_.ca_path = dir_ + "/ca.pem";
    config_.cert_path = dir_ + "/robot-01.pem";
    config_.key_path = dir_ + "/robot-01.key";
  }
  void TearDown() override {
    for (const char* f : {"ca.pem", "robot-01.pem", "robot-01.key", "robot-02.pem", "robot-02.key",
                          "other.pem", "other-ca.pem", "expired.pem", "expired.key", "future.pem",
                          "future.key"}) {
      ::unlink((dir_ + "/" + f).c_str());
    }
    ::rmdir(dir_.c_str());
  }
  void Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ + "/" + name) << text;
  }
  // Issues a robot-01 leaf with `o`, writes it as NAME.pem and NAME.key and configures it.
  void UseLeaf(const std::string& name, const privauction::testkit::IssueOptions& o) {
    auto leaf = pki_->Issue("robot-01", o);
    ASSERT_TRUE(leaf.ok());
    Write(name + ".pem", leaf->cert_pem);
    Write(name + ".key", leaf->key_pem);
    ::chmod((dir_ + "/" + name + ".key").c_str(), 0600);
    config_.cert_path = dir_ + "/" + name + ".pem";
    config_.key_path = dir_ + "/" + name + ".key";
  }
  static bool Mentions(const std::vector<std::string>& problems, const std::string& needle) {
    for (const auto& p : problems) {
      if (p.find(needle) != std::string::npos) return true;
    }
    return false;
  }
  static std::string Join(const std::vector<std::string>& v) {
    std::string out;
    for (const auto& s : v) out += s + "\n";
    return out;
  }

  std::string dir_;
  std::unique_ptr<privauction::testkit::TestPki> pki_;
  DaemonConfig config_;
};

TEST_F(CheckSetupTest, AGoodSetupHasNoProblems) {
  const auto problems = CheckSetup(config_);
  EXPECT_TRUE(problems.empty()) << Join(problems);
}

TEST_F(CheckSetupTest, CertificateForAnotherPeer) {
  config_.cert_path = dir_ + "/robot-02.pem";
  config_.key_path = dir_ + "/robot-02.key";
  const auto problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "does not name this peer's id \"robot-01\"")) << Join(problems);
}

TEST_F(CheckSetupTest, KeyOfAnotherCertificate) {
  config_.key_path = dir_ + "/robot-02.key";
  const auto problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "tls.key " + config_.key_path + ": does not match tls.certificate " +
                                     config_.cert_path))
      << Join(problems);
  EXPECT_EQ(problems.size(), 1u) << Join(problems);
  // Never key material in a message.
  EXPECT_FALSE(Mentions(problems, "PRIVATE KEY")) << Join(problems);
}

TEST_F(CheckSetupTest, MissingFilesAreNamed) {
  config_.ca_path = dir_ + "/absent-ca.pem";
  config_.key_path = dir_ + "/absent.key";
  const auto problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "tls.ca: cannot read " + dir_ + "/absent-ca.pem")) << Join(problems);
  EXPECT_TRUE(Mentions(problems, "tls.key: cannot read " + dir_ + "/absent.key")) << Join(problems);
  // Missing, not merely unreadable: the reason is named.
  EXPECT_TRUE(Mentions(problems, "absent-ca.pem: No such file or directory")) << Join(problems);
}

TEST_F(CheckSetupTest, NothingToProvisionWhenTheFilesExist) {
  EXPECT_TRUE(ProvisioningSteps(config_).empty()) << Join(ProvisioningSteps(config_));
}

TEST_F(CheckSetupTest, ProvisioningStepsOfAFreshInstall) {
  config_.path = dir_ + "/privauctiond.conf";
  config_.ca_path = dir_ + "/new/ca.pem";
  config_.cert_path = dir_ + "/new/robot-01.pem";
  config_.key_path = dir_ + "/new/robot-01.key";
  const auto steps = ProvisioningSteps(config_);
  EXPECT_TRUE(Mentions(steps, "to provision peer robot-01")) << Join(steps);
  EXPECT_TRUE(Mentions(steps, "privauctionctl cert request --id robot-01 --out " + dir_ + "/new"))
      << Join(steps);
  EXPECT_TRUE(Mentions(steps, "chgrp privauctiond " + config_.key_path)) << Join(steps);
  EXPECT_TRUE(Mentions(steps, "privauctionctl cert sign --ca CA_DIR --csr robot-01.csr --out "
                              "robot-01.pem --id robot-01"))
      << Join(steps);
  EXPECT_TRUE(Mentions(steps, "copy robot-01.pem back to " + config_.cert_path)) << Join(steps);
  EXPECT_TRUE(Mentions(steps, "CA_DIR/ca.pem to " + config_.ca_path)) << Join(steps);
  EXPECT_TRUE(Mentions(steps, "privauctiond --check --config " + config_.path)) << Join(steps);
  EXPECT_FALSE(Mentions(steps, "[[peers]]")) << Join(steps);  // no example peers listed
}

TEST_F(CheckSetupTest, ProvisioningStepsForWhatIsMissing) {
  config_.cert_path = dir_ + "/robot-01-new.pem";  // the key exists: no new key is asked for
  auto steps = ProvisioningSteps(config_);
  EXPECT_FALSE(Mentions(steps, "cert request")) << Join(steps);
  EXPECT_TRUE(Mentions(steps, "cert sign")) << Join(steps);
  EXPECT_FALSE(Mentions(steps, "ca.pem to")) << Join(steps);
  config_.cert_path = dir_ + "/robot-01.pem";
  config_.key_path = dir_ + "/keys/this-robot.key";  // cert request names the key after the id
  config_.peers = {{"robot-02", PeerRole::kRobot, "192.0.2.12", 7300}};
  steps = ProvisioningSteps(config_);
  EXPECT_TRUE(Mentions(steps, "name " + dir_ + "/keys/robot-01.key as [tls] key")) << Join(steps);
  EXPECT_TRUE(Mentions(steps, "[[peers]]")) << Join(steps);  // the shipped examples
}

TEST_F(CheckSetupTest, NotPem) {
  Write("other.pem", "hello\n");
  config_.cert_path = dir_ + "/other.pem";
  auto problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "no PEM certificate")) << Join(problems);
  config_.cert_path = dir_ + "/robot-01.pem";
  config_.key_path = dir_ + "/other.pem";
  problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "no PEM private key")) << Join(problems);
}

TEST_F(CheckSetupTest, CertificateOfAnotherCa) {
  auto other = privauction::testkit::TestPki::Create("other-ca");
  ASSERT_TRUE(other.ok());
  Write("other-ca.pem", other->ca_cert_pem());
  config_.ca_path = dir_ + "/other-ca.pem";
  const auto problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "not accepted by the CA")) << Join(problems);
}

TEST_F(CheckSetupTest, ExpiredCertificate) {
  privauction::testkit::IssueOptions o;
  o.expired = true;
  ASSERT_NO_FATAL_FAILURE(UseLeaf("expired", o));
  const auto problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "expired on ")) << Join(problems);
  EXPECT_TRUE(Mentions(problems, "this machine's clock says ")) << Join(problems);
}

TEST_F(CheckSetupTest, NotYetValidNamesTheClock) {
  privauction::testkit::IssueOptions o;
  o.not_yet_valid = true;
  ASSERT_NO_FATAL_FAILURE(UseLeaf("future", o));
  const auto problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "tls.certificate " + config_.cert_path + ": not valid yet: valid "
                                 "from "))
      << Join(problems);
  EXPECT_TRUE(Mentions(problems, " GMT (this machine's clock says ")) << Join(problems);
  EXPECT_TRUE(Mentions(problems, "check it with timedatectl")) << Join(problems);
}

TEST_F(CheckSetupTest, WorldReadableKeyAndUnknownGroup) {
  ::chmod(config_.key_path.c_str(), 0644);
  config_.api.group = "no-such-group-privauctiond";
  const auto problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "readable by every user (mode 0644)")) << Join(problems);
  EXPECT_TRUE(Mentions(problems, "api.group \"no-such-group-privauctiond\": no such group"))
      << Join(problems);
  EXPECT_EQ(problems.size(), 2u) << Join(problems);
}

// Issue 23: a key readable by a group (the API group, robot software) passed the check.
TEST_F(CheckSetupTest, KeyReadableByTheApiGroup) {
  const std::string& key = config_.key_path;
  ASSERT_EQ(::chown(key.c_str(), static_cast<uid_t>(-1), ::getegid()), 0);
  ASSERT_EQ(::chmod(key.c_str(), 0640), 0);
  const struct group* own = ::getgrgid(::getegid());
  ASSERT_NE(own, nullptr);
  config_.api.group = own->gr_name;  // this process's group is the API socket's
  const auto problems = CheckSetup(config_);
  ASSERT_EQ(problems.size(), 1u) << Join(problems);
  EXPECT_TRUE(Mentions(problems, "tls.key " + key + ": readable by group " + own->gr_name +
                                     ", the API socket's group (robot software) (mode 0640); "
                                     "chmod 0600 " + key))
      << Join(problems);
}

TEST_F(CheckSetupTest, KeyReadableByAnotherGroup) {
  gid_t other = 0;
  if (::geteuid() == 0) {
    other = ::getegid() == 65534 ? 65533 : 65534;  // root may give a file any group
  } else {
    gid_t groups[64];
    const int n = ::getgroups(64, groups);
    for (int i = 0; i < n && other == 0; ++i) {
      if (groups[i] != ::getegid()) other = groups[i];
    }
    if (other == 0) GTEST_SKIP() << "needs root or a supplementary group";
  }
  const std::string& key = config_.key_path;
  ASSERT_EQ(::chown(key.c_str(), static_cast<uid_t>(-1), other), 0);
  ASSERT_EQ(::chmod(key.c_str(), 0640), 0);
  auto problems = CheckSetup(config_);
  ASSERT_EQ(problems.size(), 1u) << Join(problems);
  EXPECT_TRUE(Mentions(problems, "tls.key " + key + ": readable by group ")) << Join(problems);
  EXPECT_TRUE(Mentions(problems, ", which is not this daemon's own group (")) << Join(problems);
  EXPECT_TRUE(Mentions(problems, "(mode 0640); chmod 0600 " + key)) << Join(problems);
  // Others without read are flagged too: any bit for the group or others but group read.
  ASSERT_EQ(::chmod(key.c_str(), 0602), 0);
  problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "writable or executable by every user (mode 0602)"))
      << Join(problems);
  ASSERT_EQ(::chmod(key.c_str(), 0600), 0);
  problems = CheckSetup(config_);
  EXPECT_TRUE(problems.empty()) << Join(problems);
}

// The packaged layout (root:privauctiond 0640, the daemon running as group privauctiond):
// read by the daemon's own group, which nobody else is in, passes; writing by it does not.
TEST_F(CheckSetupTest, KeyReadableByTheDaemonsOwnGroupOnly) {
  const struct group* own = ::getgrgid(::getegid());
  ASSERT_NE(own, nullptr);
  const struct passwd* me = ::getpwuid(::geteuid());
  for (char** m = own->gr_mem; *m != nullptr; ++m) {
    if (me == nullptr || std::string(*m) != me->pw_name) {
      GTEST_SKIP() << "group " << own->gr_name << " has other members";
    }
  }
  const std::string& key = config_.key_path;
  ASSERT_EQ(::chown(key.c_str(), static_cast<uid_t>(-1), ::getegid()), 0);
  ASSERT_EQ(::chmod(key.c_str(), 0640), 0);
  auto problems = CheckSetup(config_);
  EXPECT_TRUE(problems.empty()) << Join(problems);
  ASSERT_EQ(::chmod(key.c_str(), 0660), 0);
  problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "tls.key " + key + ": writable or executable by group " +
                                     own->gr_name + " (mode 0660)"))
      << Join(problems);
}

// Issue 26: --check as root reads every file; CheckUserAccess asks whether the daemon's user
// could, by the mode bits of each file and of the directories above it. User nobody stands in
// for the packaged user privauctiond.
TEST_F(CheckSetupTest, UserAccessFollowsTheModeBitsOfFilesAndDirectories) {
  const struct passwd* nobody = ::getpwnam("nobody");
  if (nobody == nullptr || ::geteuid() == nobody->pw_uid) GTEST_SKIP() << "needs user nobody";
  ASSERT_EQ(::chmod(dir_.c_str(), 0700), 0);  // mkdtemp's mode: nobody may not enter it
  auto problems = CheckUserAccess(config_, "nobody");
  EXPECT_EQ(problems.size(), 3u) << Join(problems);
  EXPECT_TRUE(Mentions(problems, "tls.key " + config_.key_path + ": user nobody may not enter "
                                 "directory " + dir_ + " ("))
      << Join(problems);
  ASSERT_EQ(::chmod(dir_.c_str(), 0755), 0);
  ASSERT_EQ(::chmod(config_.ca_path.c_str(), 0644), 0);
  ASSERT_EQ(::chmod(config_.cert_path.c_str(), 0644), 0);
  ASSERT_EQ(::chmod(config_.key_path.c_str(), 0600), 0);
  problems = CheckUserAccess(config_, "nobody");
  ASSERT_EQ(problems.size(), 1u) << Join(problems);
  EXPECT_TRUE(Mentions(problems, "tls.key " + config_.key_path + ": user nobody may not read it"))
      << Join(problems);
  EXPECT_TRUE(Mentions(problems, " 0600); chgrp nobody " + config_.key_path + " && chmod 0640 " +
                                     config_.key_path))
      << Join(problems);
  ASSERT_EQ(::chmod(config_.key_path.c_str(), 0604), 0);  // others may read: so may nobody
  EXPECT_TRUE(CheckUserAccess(config_, "nobody").empty());
  if (::geteuid() == 0) {  // its owner may read it; so may its group, at 0640
    ASSERT_EQ(::chown(config_.key_path.c_str(), nobody->pw_uid, static_cast<gid_t>(-1)), 0);
    EXPECT_TRUE(CheckUserAccess(config_, "nobody").empty())
        << Join(CheckUserAccess(config_, "nobody"));
    ASSERT_EQ(::chown(config_.key_path.c_str(), 0, nobody->pw_gid), 0);
    ASSERT_EQ(::chmod(config_.key_path.c_str(), 0640), 0);
    EXPECT_TRUE(CheckUserAccess(config_, "nobody").empty())
        << Join(CheckUserAccess(config_, "nobody"));
  }
  EXPECT_TRUE(CheckUserAccess(config_, "no-such-user-here").empty());
}

// Issue 23: SAN matching was ASCII case-insensitive (X509_check_host).
TEST_F(CheckSetupTest, CertificateNamingTheIdInUpperCaseIsRefused) {
  privauction::testkit::IssueOptions o;
  o.extra_dns_names = {"ROBOT-01"};
  auto leaf = pki_->Issue("robot-09", o);  // DNS:robot-09, DNS:ROBOT-01
  ASSERT_TRUE(leaf.ok());
  Write("other.pem", leaf->cert_pem);
  Write("expired.key", leaf->key_pem);  // a name TearDown removes
  ::chmod((dir_ + "/expired.key").c_str(), 0600);
  config_.cert_path = dir_ + "/other.pem";
  config_.key_path = dir_ + "/expired.key";
  const auto problems = CheckSetup(config_);
  EXPECT_TRUE(Mentions(problems, "does not name this peer's id \"robot-01\"")) << Join(problems);
}

}  // namespace
}  // namespace privauctiond
