// Tests of privauctionctl's pure pieces: values and ids from the command line, the fleet plan
// and config text of fleet-init, and how answers of the daemon are shown.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ctl_format.h"
#include "fleet_init.h"
#include "privauctiond/config.h"
#include "values.h"

namespace privauctiond::ctl {
namespace {

using nlohmann::json;

TEST(ParseValuesTest, IntegersWithSpacesAndSigns) {
  auto v = ParseValues(" 5, -3,+7 ,\n-9223372036854775808,9223372036854775807\n");
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  EXPECT_EQ(*v, (std::vector<int64_t>{5, -3, 7, INT64_MIN, INT64_MAX}));
}

TEST(ParseValuesTest, ErrorsNameThePositionNeverTheValue) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "no values given"},
      {" \n", "no values given"},
      {"1,,3", "value 2 of 3 is empty"},
      {"1,2,", "value 3 of 3 is empty"},
      {"1,4711x", "value 2 of 2 is not an integer"},
      {"0x10", "value 1 of 1 is not an integer"},
      {"1e3", "value 1 of 1 is not an integer"},
      {"+-3", "value 1 of 1 is not an integer"},
      {"+", "value 1 of 1 is not an integer"},
      {"1 2", "value 1 of 1 is not an integer"},
      {"9223372036854775808", "value 1 of 1 does not fit in 64 bits"},
  };
  for (const auto& [text, want] : cases) {
    auto v = ParseValues(text);
    ASSERT_FALSE(v.ok()) << text;
    EXPECT_EQ(v.status().message(), want) << text;
    EXPECT_EQ(v.status().message().find("4711"), std::string::npos);
  }
}

TEST(ParseTaskNamesTest, NamesAndErrors) {
  auto names = ParseTaskNames("ride-1,ride 2,r3");
  ASSERT_TRUE(names.ok());
  EXPECT_EQ(*names, (std::vector<std::string>{"ride-1", "ride 2", "r3"}));
  EXPECT_FALSE(ParseTaskNames("a,,b").ok());
  // The API's rule (auction_names.h): 1 to 256 bytes without control characters, UTF-8 welcome.
  EXPECT_TRUE(ParseTaskNames(std::string(256, 'n')).ok());
  EXPECT_FALSE(ParseTaskNames(std::string(257, 'n')).ok());
  EXPECT_FALSE(ParseTaskNames("a\tb").ok());
  EXPECT_FALSE(ParseTaskNames("a\x7f").ok());
  EXPECT_TRUE(ParseTaskNames("Gare du Nord,K\xc3\xb6ln Hbf").ok());
}

TEST(ValidateAuctionIdTest, TheApiRule) {
  for (const char* ok : {"a", "A1.b_c-d", "2026-05-01.morning"}) {
    EXPECT_TRUE(ValidateAuctionId(ok).ok()) << ok;
  }
  EXPECT_TRUE(ValidateAuctionId(std::string(64, 'x')).ok());
  for (const std::string& bad : std::vector<std::string>{"", "a b", "a/b", "\xc3\xa4",
                                                         std::string(65, 'x')}) {
    EXPECT_FALSE(ValidateAuctionId(bad).ok()) << bad;
  }
}

TEST(PlanFleetTest, IdsPortsAndPaths) {
  FleetInitOptions o;
  o.dir = "/tmp/some/fleet/";
  o.robots = 2;
  o.helpers = 1;
  o.base_port = 9000;
  auto peers = PlanFleet(o);
  ASSERT_TRUE(peers.ok()) << peers.status().ToString();
  ASSERT_EQ(peers->size(), 3u);
  EXPECT_EQ((*peers)[0].id, "robot-01");
  EXPECT_EQ((*peers)[1].id, "robot-02");
  EXPECT_EQ((*peers)[2].id, "helper-01");
  EXPECT_EQ((*peers)[2].role, "helper");
  EXPECT_EQ((*peers)[1].listen, "127.0.0.1:9001");
  EXPECT_EQ((*peers)[0].socket, "/tmp/some/fleet/robot-01/api.sock");
  EXPECT_EQ((*peers)[0].config, "/tmp/some/fleet/robot-01/privauctiond.conf");

  o.helpers = 0;
  auto small = PlanFleet(o);
  ASSERT_FALSE(small.ok());
  EXPECT_NE(small.status().message().find("t = 0"), std::string::npos);
  EXPECT_NE(small.status().message().find("--helpers 1"), std::string::npos);
  o.robots = 12;
  o.base_port = 65530;
  EXPECT_FALSE(PlanFleet(o).ok());
  o.base_port = 7300;
  o.dir = "/tmp/" + std::string(100, 'd');
  EXPECT_NE(PlanFleet(o).status().message().find("107 bytes"), std::string::npos);
}

TEST(FleetConfigTextTest, LayoutOfTheShippedConfig) {
  FleetInitOptions o;
  o.dir = "/tmp/f";
  o.robots = 3;
  auto peers = PlanFleet(o);
  ASSERT_TRUE(peers.ok());
  const std::string text = FleetConfigText((*peers)[1], *peers, o);
  const std::vector<std::string> in_order = {
      "[peer]\nid = \"robot-02\"\nrole = \"robot\"\nlisten = \"127.0.0.1:7301\"\n",
      "[tls]\nca = \"/tmp/f/robot-02/ca.pem\"\ncertificate = \"/tmp/f/robot-02/robot-02.pem\"\n"
      "key = \"/tmp/f/robot-02/robot-02.key\"\n",
      "[[peers]]\nid = \"robot-01\"\nrole = \"robot\"\naddress = \"127.0.0.1:7300\"\n",
      "[[peers]]\nid = \"robot-03\"\nrole = \"robot\"\naddress = \"127.0.0.1:7302\"\n",
      "[api]\nsocket = \"/tmp/f/robot-02/api.sock\"\n",
      "[log]\nlevel = \"info\"\n"};
  size_t at = 0;
  for (const std::string& part : in_order) {
    const size_t found = text.find(part, at);
    ASSERT_NE(found, std::string::npos) << part << "\nin\n" << text;
    at = found + part.size();
  }
  EXPECT_EQ(text.find("id = \"robot-02\"", text.find("[[peers]]")), std::string::npos);
}

// --committee C: the helpers first, then robot-01, ...; the key in every config, which parses.
TEST(FleetConfigTextTest, CommitteeHelpersFirst) {
  FleetInitOptions o;
  o.dir = "/tmp/f";
  o.robots = 4;
  o.helpers = 1;
  o.committee = 3;
  auto peers = PlanFleet(o);
  ASSERT_TRUE(peers.ok()) << peers.status().ToString();
  std::vector<std::string> members;
  for (const FleetPeer& p : *peers) {
    if (p.committee) members.push_back(p.id);
  }
  EXPECT_EQ(members, (std::vector<std::string>{"robot-01", "robot-02", "helper-01"}));
  const std::string text = FleetConfigText((*peers)[3], *peers, o);
  EXPECT_NE(text.find("[auction]\n"), std::string::npos) << text;
  EXPECT_NE(text.find("committee = [\"robot-01\", \"robot-02\", \"helper-01\"]\n"),
            std::string::npos)
      << text;
  auto c = ParseConfig(text, "robot-04.conf");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->auction.committee.size(), 3u);
  EXPECT_EQ(UnlinkedPeers(*c), std::vector<std::string>{"robot-03"});
  o.committee = 2;
  EXPECT_NE(PlanFleet(o).status().message().find("--committee must be between 3 and"),
            std::string::npos);
  o.committee = 6;
  EXPECT_FALSE(PlanFleet(o).ok());
  o.committee = 0;
  ASSERT_TRUE(PlanFleet(o).ok());
  EXPECT_EQ(FleetConfigText((*PlanFleet(o))[0], *PlanFleet(o), o).find("committee"),
            std::string::npos);
}

TEST(TomlQuoteTest, Escapes) {
  EXPECT_EQ(TomlQuote("a\"b\\c\nd"), "\"a\\\"b\\\\c\\u000ad\"");
}

TEST(ViewResultTest, StatesAndExitCodes) {
  auto v = ViewResult(json::parse(R"({"ok":true,"auction":"a1","state":"assigned","task":2})"));
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->line, "auction a1: assigned task 2");
  EXPECT_EQ(v->exit_code, kExitOk);
  EXPECT_EQ(ViewResult(json::parse(R"({"auction":"a","state":"unassigned","task":null})"))
                ->exit_code,
            kExitOk);
  EXPECT_EQ(ViewResult(json::parse(R"({"auction":"a","state":"pending"})"))->exit_code,
            kExitPending);
  EXPECT_EQ(ViewResult(json::parse(R"({"auction":"a","state":"aborted","reason":"x"})"))
                ->exit_code,
            kExitAborted);
  EXPECT_FALSE(ViewResult(json::parse(R"({"auction":"a","state":"assigned"})")).ok());
  EXPECT_FALSE(ViewResult(json::parse(R"({"auction":"a","state":7})")).ok());
  const json j = ResultJson(json::parse(R"({"ok":true,"auction":"a","state":"pending"})"));
  EXPECT_TRUE(j.contains("task") && j["task"].is_null());
  EXPECT_EQ(j["ok"], true);  // the same object as the socket's
}

TEST(FormatStatusTest, OddShapesGiveAnErrorNotACrash) {
  EXPECT_TRUE(FormatStatus(json::parse(R"({"ok":true})")).ok());
  (void)FormatStatus(json::parse(R"({"ok":true,"peers":"many"})"));  // never a crash
  EXPECT_TRUE(FormatStatus(json::parse(R"({"ok":true,"last_auction":{"iterations":"x"}})")).ok());
  EXPECT_EQ(FormatStatus(json::parse(R"({"last_auction":{"iterations":1,"rounds":"x"}})"))
                .status()
                .code(),
            privauction::StatusCode::kDataLoss);
}

TEST(FormatStatusTest, RunningLineSaysWhenTheSessionIsBeingSetUp) {
  const auto text = [](const char* stage) {
    json s = json::parse(R"({"ok":true,"running":{"id":"a7","tasks":5,"not_ready":[]}})");
    s["running"]["stage"] = stage;
    const auto r = FormatStatus(s);
    EXPECT_TRUE(r.ok());
    return r.ok() ? *r : std::string();
  };
  EXPECT_NE(text("setup").find("running: a7 (5 tasks), setting up\n"), std::string::npos)
      << text("setup");
  EXPECT_NE(text("auction").find("running: a7 (5 tasks)\n"), std::string::npos) << text("auction");
}

TEST(FormatStatusTest, AnAuctionsValueRangeIsShownWithItsTasks) {
  const auto r = FormatStatus(json::parse(
      R"({"ok":true,"running":{"id":"a7","tasks":5,"value_bits":9,"not_ready":[]},)"
      R"("waiting":[{"id":"a8","tasks":3,"value_bits":16,"not_ready":["robot-02"]}]})"));
  ASSERT_TRUE(r.ok());
  EXPECT_NE(r->find("running: a7 (5 tasks, value_bits 9)\n"), std::string::npos) << *r;
  EXPECT_NE(r->find("  a8 (3 tasks, value_bits 16), not ready: robot-02\n"), std::string::npos)
      << *r;
}

}  // namespace
}  // namespace privauctiond::ctl
