// Tests of the fleet service's stateless pieces: the control-message codec (round trips, every
// malformed field, seeded mutation fuzzing that never crashes and never echoes payload bytes),
// the canonical task list and its hash, the party order for the core, the readiness rules.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <random>
#include <thread>
#include <string>
#include <vector>

#include "privauction/testkit/loopback_fleet.h"
#include "privauction/cost_model.h"
#include "privauctiond/auction_run.h"
#include "privauctiond/config.h"
#include "privauctiond/control_message.h"
#include "privauctiond/party_order.h"
#include "privauctiond/readiness.h"
#include "privauctiond/service_records.h"
#include "privauctiond/start_plan.h"
#include "privauctiond/start_rules.h"
#include "privauctiond/submission_check.h"

namespace privauctiond {
namespace {

using privauction::Bytes;

const std::string kHashA(64, 'a');
const std::string kHashB = std::string(63, 'b') + "0";

TEST(ControlMessage, RoundTrips) {
  const ReadyMessage ready{{ReadyEntry{"a1", 3, 9, kHashA, 0},
                            ReadyEntry{std::string(64, 'Z'), 65535, kMaxValueBits, kHashB,
                                       kMaxAttempts - 1}}};
  auto r = DecodeControl(EncodeControl(ready));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(std::holds_alternative<ReadyMessage>(*r));
  EXPECT_EQ(std::get<ReadyMessage>(*r).entries, ready.entries);

  auto empty = DecodeControl(EncodeControl(ReadyMessage{}));
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(std::get<ReadyMessage>(*empty).entries.empty());

  const StartMessage start{"job-7.x_y", 0x0123456789abcdefULL, 5, kMinValueBits, kHashB, 3,
                           0x8000000000000005ULL};
  auto s = DecodeControl(EncodeControl(start));
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  const auto& gs = std::get<StartMessage>(*s);
  EXPECT_EQ(gs.auction, start.auction);
  EXPECT_EQ(gs.session, start.session);
  EXPECT_EQ(gs.tasks, 5);
  EXPECT_EQ(gs.value_bits, kMinValueBits);
  EXPECT_EQ(gs.task_hash, kHashB);
  EXPECT_EQ(gs.attempt, 3);
  EXPECT_EQ(gs.participants, 0x8000000000000005ULL);

  auto d = DecodeControl(EncodeControl(DeclineMessage{"a1", 42}));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(std::get<DeclineMessage>(*d).auction, "a1");
  EXPECT_EQ(std::get<DeclineMessage>(*d).session, 42u);
}

void ExpectDataLoss(const Bytes& b, const std::string& needle) {
  auto r = DecodeControl(b);
  ASSERT_FALSE(r.ok()) << "accepted: " << needle;
  EXPECT_EQ(r.status().code(), privauction::StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find(needle), std::string::npos) << r.status().message();
}

TEST(ControlMessage, RefusesEveryMalformedField) {
  ExpectDataLoss({}, "truncated at kind");
  ExpectDataLoss({9}, "unknown kind 9");
  Bytes start = EncodeControl(StartMessage{"a1", 7, 3, 16, kHashA, 0, 1});
  for (size_t cut = 1; cut < start.size(); ++cut) {
    ExpectDataLoss(Bytes(start.begin(), start.begin() + static_cast<std::ptrdiff_t>(cut)),
                   "truncated");
  }
  Bytes trailing = start;
  trailing.push_back(0);
  ExpectDataLoss(trailing, "trailing bytes");
  ExpectDataLoss(EncodeControl(StartMessage{"a1", 0, 3, 16, kHashA, 0, 1}), "session is 0");
  ExpectDataLoss(EncodeControl(StartMessage{"a b", 7, 3, 16, kHashA, 0, 1}), "not a valid auction id");
  ExpectDataLoss(EncodeControl(StartMessage{"", 7, 3, 16, kHashA, 0, 1}), "not a valid auction id");
  ExpectDataLoss(EncodeControl(StartMessage{"a1", 7, 0, 16, kHashA, 0, 1}), "tasks is 0");
  ExpectDataLoss(EncodeControl(StartMessage{"a1", 7, 3, 16, std::string(64, 'A'), 0, 1}), "lowercase hex");
  ExpectDataLoss(EncodeControl(ReadyMessage{{ReadyEntry{"a\n", 1, 16, kHashA}}}),
                 "not a valid auction id");
  // A value range outside 2..40 and not 0 (derived), in a start and in a ready entry.
  for (int bits : {1, kMaxValueBits + 1, 255}) {
    const std::string what = "value bits is outside 2..40 and not 0 (derived)";
    ExpectDataLoss(EncodeControl(StartMessage{"a1", 7, 3, bits, kHashA, 0, 1}), what);
    ExpectDataLoss(EncodeControl(ReadyMessage{{ReadyEntry{"a1", 3, bits, kHashA}}}), what);
  }
  const StartMessage derived{"a1", 7, 3, kDerivedValueBits, kHashA, 0, 1};
  auto d = DecodeControl(EncodeControl(derived));
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(std::get<StartMessage>(*d).value_bits, kDerivedValueBits);
  ExpectDataLoss(EncodeControl(StartMessage{"a1", 7, 3, 16, kHashA, 0, 0}),
                 "participants is empty");
  ExpectDataLoss(EncodeControl(StartMessage{"a1", 7, 3, 16, kHashA, kMaxAttempts, 1}),
                 "attempt is 8, above 7");
  ExpectDataLoss(EncodeControl(ReadyMessage{{ReadyEntry{"a1", 3, 16, kHashA, 200}}}),
                 "attempt is 200, above 7");
  Bytes many = {1, 0x01, 0x04};  // 1025 entries announced
  ExpectDataLoss(many, "more than 1024 entries");
}

TEST(ControlMessage, MutationFuzzNeverCrashesOrEchoes) {
  std::mt19937_64 g(99);
  const std::vector<Bytes> seeds = {
      EncodeControl(ReadyMessage{{ReadyEntry{"secret-id", 3, 16, kHashA}, ReadyEntry{"b", 2, 9, kHashB}}}),
      EncodeControl(StartMessage{"secret-id", 77, 4, 12, kHashB}),
      EncodeControl(DeclineMessage{"secret-id", 5})};
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    Bytes b = seeds[g() % seeds.size()];
    const int edits = 1 + static_cast<int>(g() % 4);
    for (int k = 0; k < edits; ++k) {
      switch (g() % 3) {
        case 0: if (!b.empty()) b[g() % b.size()] = static_cast<uint8_t>(g()); break;
        case 1: if (!b.empty()) b.erase(b.begin() + static_cast<std::ptrdiff_t>(g() % b.size())); break;
        default: b.insert(b.begin() + static_cast<std::ptrdiff_t>(g() % (b.size() + 1)),
                          static_cast<uint8_t>(g()));
      }
    }
    auto r = DecodeControl(b);
    if (r.ok()) {
      ++accepted;
      EXPECT_EQ(DecodeControl(EncodeControl(*r)).ok(), true);
    } else {
      EXPECT_EQ(r.status().message().find("secret"), std::string::npos);
    }
  }
  std::printf("[ figures ] %d of 20000 mutated control messages still parse\n", accepted);
}

TEST(ControlMessage, AuctionIdRuleAndTaskListHash) {
  EXPECT_TRUE(IsValidFleetAuctionId("A-z_0.9"));
  EXPECT_TRUE(IsValidFleetAuctionId(std::string(64, 'x')));
  EXPECT_FALSE(IsValidFleetAuctionId(std::string(65, 'x')));
  EXPECT_FALSE(IsValidFleetAuctionId(""));
  EXPECT_FALSE(IsValidFleetAuctionId("a/b"));
  EXPECT_FALSE(IsValidFleetAuctionId("\xc3\xa9"));
  EXPECT_EQ(CanonicalTaskList(2, {}), "tasks 2\n");
  EXPECT_EQ(CanonicalTaskList(2, {"a:b", "c"}), "tasks 2\n3:a:b\n1:c\n");
  // Unambiguous: names cannot shift into each other.
  EXPECT_NE(FleetTaskListHash(2, {"a\n1:b", "c"}), FleetTaskListHash(2, {"a", "b\n1:c"}));
  EXPECT_NE(FleetTaskListHash(2, {}), FleetTaskListHash(3, {}));
  EXPECT_EQ(FleetTaskListHash(3, {}).size(), kTaskHashChars);
}

TEST(PartyOrder, RobotsSortedThenHelpersSorted) {
  // Mesh order is the sorted ids: a-helper, b-robot, c-helper, d-robot.
  const PartyOrder o = PartyOrder::Make({"a-helper", "b-robot", "c-helper", "d-robot"},
                                        {PeerRole::kHelper, PeerRole::kRobot, PeerRole::kHelper,
                                         PeerRole::kRobot});
  EXPECT_EQ(o.ids, (std::vector<std::string>{"b-robot", "d-robot", "a-helper", "c-helper"}));
  EXPECT_EQ(o.to_mesh, (std::vector<int>{1, 3, 0, 2}));
  EXPECT_EQ(o.to_core, (std::vector<int>{2, 0, 3, 1}));
  EXPECT_EQ(o.robots, 2);
  EXPECT_EQ(o.helpers, 2);
  for (int c = 0; c < 4; ++c) EXPECT_EQ(o.to_core[o.to_mesh[c]], c);
}

PartyOrder Robots(int robots, int helpers) {
  std::vector<std::string> ids;
  std::vector<PeerRole> roles;
  for (int i = 0; i < robots + helpers; ++i) {
    ids.push_back((i < robots ? "robot-" : "zhelper-") + std::to_string(10 + i));
    roles.push_back(i < robots ? PeerRole::kRobot : PeerRole::kHelper);
  }
  return PartyOrder::Make(ids, roles);
}

// Blame (issue 23): another party's abort is its claim and names the party that reports it.
// Issue 26: one agreed abort gives one text on every party, whoever reported it (before, the
// reporter wrote "peer robot-12 lost ... (link: ...)" with its own link's error, and the others
// "robot-10 reports robot-12 lost").
TEST(FleetAbortReason, TheSameTextOnEveryPartyWithTheReporterNamed) {
  using privauction::AbortInfo;
  using privauction::StatusCode;
  const PartyOrder o = Robots(4, 0);  // robot-10 .. robot-13
  auto reason = [&](int culprit, int reporter, StatusCode cause) {
    return FleetAbortReason(privauction::Status::Aborted(AbortInfo{9, 40, culprit, cause, reporter}),
                            o);
  };
  EXPECT_EQ(reason(2, 1, StatusCode::kUnavailable),
            "aborted at step 40: robot-11 reports robot-12 lost (link down or peer stopped)");
  EXPECT_EQ(reason(1, 1, StatusCode::kDataLoss),
            "aborted at step 40: robot-11 reports that it sent a malformed or inconsistent "
            "message");
  EXPECT_EQ(reason(-1, 3, StatusCode::kDeadlineExceeded),
            "aborted at step 40: robot-13 reports DEADLINE_EXCEEDED");
  EXPECT_EQ(reason(2, -1, StatusCode::kUnavailable),
            "aborted at step 40: robot-12 lost (link down or peer stopped)");
  EXPECT_EQ(reason(9, 7, StatusCode::kUnavailable), "aborted at step 40: UNAVAILABLE");
  // Not an agreed abort: the status's own (public) message.
  EXPECT_EQ(FleetAbortReason(privauction::Status::ResourceExhausted("iteration cap of 5 reached"),
                             o),
            "iteration cap of 5 reached");
}

// What the daemon runs: the cost model's choice on the configured link unless the config fixes
// a variant; the choice is in the session proposal, so daemons configured differently fail at
// set-up instead of running different protocols.
TEST(FleetVariants, CostModelOnTheConfiguredLinkOrWhatTheConfigFixes) {
  using privauction::ArgmaxMethod;
  using privauction::Relay;
  using privauction::SquareOpening;
  AuctionConfig wifi;
  const AuctionJob seven{"a1", 1, 7, 16, kHashA, {}};
  auto v = FleetVariants(Robots(7, 0), wifi, seven);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  // As ChooseVariants on the same shape (what privauction-sim auction reports).
  const privauction::VariantChoice want = privauction::ChooseVariants(
      privauction::AuctionCostShape(AuctionParamsFor(wifi), 7, 7, 7, true), wifi.link);
  EXPECT_EQ(v->relay, want.relay);
  EXPECT_EQ(v->variants.argmax, want.variants.argmax);
  EXPECT_EQ(v->variants.squares, SquareOpening::kDirect);
  EXPECT_EQ(v->relay, Relay::kKing);  // 7 robots on Wi-Fi: the lean protocol

  AuctionConfig fixed;
  fixed.variants.relay = Relay::kAllToAll;
  fixed.variants.argmax = ArgmaxMethod::kAllPairs;
  fixed.variants.squares = SquareOpening::kReduced;
  v = FleetVariants(Robots(7, 0), fixed, seven);
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(privauction::VariantsText(v->relay, v->variants),
            "relay=all-to-all,argmax=all-pairs,squares=reduced");
  const auto a = FleetProposal(Robots(7, 0), wifi, seven, *FleetVariants(Robots(7, 0), wifi, seven));
  const auto b = FleetProposal(Robots(7, 0), fixed, seven, *v);
  const net::FieldDifference d = net::FirstDifference(a, b);
  EXPECT_EQ(d.field, "param.variants");
  // A peer of another engine revision is refused on the very first parameter.
  ASSERT_FALSE(a.params.empty());
  EXPECT_EQ(a.params.front().first, "engine");
  EXPECT_EQ(a.params.front().second, std::to_string(privauction::kEngineRevision));
  net::SessionProposal older = a;
  older.params.front().second = "1";
  older.params.pop_back();  // and differing later too: the engine field is what is named
  EXPECT_EQ(net::FirstDifference(a, older).field, "param.engine");

  // The PRF (issue 24): a daemon set to aes among chacha20 ones (the default) is refused on
  // param.prf, with both values named.
  AuctionConfig aes = wifi;
  aes.prf = privauction::PrfKind::kAes128;
  const auto c = FleetProposal(Robots(7, 0), aes, seven, *FleetVariants(Robots(7, 0), aes, seven));
  const net::FieldDifference dp = net::FirstDifference(a, c);
  EXPECT_EQ(dp.field, "param.prf");
  EXPECT_EQ(dp.ours, "chacha20");
  EXPECT_EQ(dp.theirs, "aes");
  EXPECT_TRUE(net::FirstDifference(c, c).field.empty());

  // 13 parties: no PRSS, and direct squares still run on the all-to-all relay (zero sharings
  // come from the engine's pool in every mode); what the config fixes is what runs.
  AuctionConfig direct;
  direct.variants.squares = SquareOpening::kDirect;
  direct.variants.relay = Relay::kAllToAll;
  const auto fixed13 = FleetVariants(Robots(10, 3), direct, AuctionJob{"a2", 2, 10, 16, kHashA, {}});
  ASSERT_TRUE(fixed13.ok()) << fixed13.status().ToString();
  EXPECT_EQ(fixed13->relay, Relay::kAllToAll);
  EXPECT_EQ(fixed13->variants.squares, SquareOpening::kDirect);
  // Without PRSS the king relay deals its double sharings, and still wins on Wi-Fi.
  v = FleetVariants(Robots(10, 3), wifi, AuctionJob{"a2", 2, 10, 16, kHashA, {}});
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->relay, Relay::kKing);
  EXPECT_EQ(v->variants.squares, SquareOpening::kDirect);

  // The paper's algorithm runs with the defaults.
  AuctionConfig paper;
  paper.algorithm = privauction::AuctionAlgorithm::kPaper;
  v = FleetVariants(Robots(3, 0), paper, AuctionJob{"a3", 3, 3, 16, kHashA, {}});
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(v->relay, Relay::kAllToAll);
}

// The daemon waits through OrderedTransport, in 50 ms slices: the TLS transport's progress
// bound must still end a wait for a live peer that never sends (not be taken for the end of a
// slice and waited through until the ceiling), and the wait must show in Waiting() meanwhile.
TEST(OrderedTransport, PassesOnTheProgressBoundOfTheTlsTransport) {
  privauction::testkit::LoopbackFleetOptions fo;
  fo.parties = 2;
  fo.timing.heartbeat_interval = std::chrono::milliseconds(100);
  fo.timing.dead_after = std::chrono::milliseconds(5000);
  auto fleet = privauction::testkit::LoopbackFleet::Start(fo);
  ASSERT_TRUE(fleet.ok()) << fleet.status().ToString();
  net::TlsTransport& tls = (*fleet)->transport(0);
  tls.SetProgressBound(std::chrono::milliseconds(800));
  const PartyOrder order = PartyOrder::Make((*fleet)->ids(), {PeerRole::kRobot, PeerRole::kRobot});
  ProposalStash stash;
  OrderedTransport ordered(tls, order, 9, stash);
  std::atomic<bool> saw_wait{false};
  std::thread watch([&] {
    for (int i = 0; i < 100 && !saw_wait; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      const net::TlsTransport::WaitState w = tls.Waiting();
      // One wait across the slices: its start stays put while the slices come and go.
      if (w.waiting && w.step == 5 &&
          std::chrono::steady_clock::now() - w.since > std::chrono::milliseconds(400)) {
        saw_wait = true;
      }
    }
  });
  const auto start = std::chrono::steady_clock::now();
  auto r = ordered.Receive(order.to_core[1], 9, 5, start + std::chrono::seconds(20));
  const auto took = std::chrono::steady_clock::now() - start;
  watch.join();
  ASSERT_EQ(r.status().code(), privauction::StatusCode::kDeadlineExceeded) << r.status().ToString();
  EXPECT_NE(r.status().message().find("made no progress"), std::string::npos)
      << r.status().message();
  EXPECT_GE(took, std::chrono::milliseconds(800));
  EXPECT_LT(took, std::chrono::seconds(5));
  EXPECT_TRUE(saw_wait);
  EXPECT_TRUE((*fleet)->mesh(0).IsUp(1));  // alive all along: not the dead-link rule
}

TEST(Readiness, NotReadyReferenceAndClash) {
  // Mesh: h (helper), r1 (this robot), r2, r3.
  ReadinessTable t({"h", "r1", "r2", "r3"},
                   {PeerRole::kHelper, PeerRole::kRobot, PeerRole::kRobot, PeerRole::kRobot}, 1);
  const ReadyEntry want{"x", 3, 16, kHashA};
  ReadySet own;
  EXPECT_FALSE(t.Reference("x", own).has_value());
  t.SetPeer(2, ReadyMessage{{want}});
  ASSERT_TRUE(t.Reference("x", own).has_value());
  EXPECT_EQ(t.Reference("x", own)->task_hash, kHashA);
  EXPECT_EQ(t.NotReady(want, own), (std::vector<std::string>{"r1", "r3"}));
  own["x"] = want;
  t.SetPeer(3, ReadyMessage{{ReadyEntry{"x", 3, 16, kHashB}}});
  EXPECT_EQ(t.NotReady(want, own), (std::vector<std::string>{"r3"}));  // other list
  std::string who;
  ASSERT_TRUE(t.Clash(want, &who).has_value());
  EXPECT_EQ(who, "r3");
  t.SetPeer(3, ReadyMessage{{want}});
  EXPECT_TRUE(t.NotReady(want, own).empty());
  EXPECT_FALSE(t.Clash(want, nullptr).has_value());
  // A helper's announcements count for nothing; a peer whose link went down is not ready.
  t.SetPeer(0, ReadyMessage{{ReadyEntry{"y", 1, 16, kHashA}}});
  EXPECT_EQ(t.AnnouncedIds(), (std::set<std::string>{"x"}));
  t.ClearPeer(2);
  EXPECT_EQ(t.NotReady(want, own), (std::vector<std::string>{"r2"}));
}

// Issue 24: the value range is the auction's public metadata, agreed like its task list. A robot
// that announced the same task list with another value_bits is not ready and clashes, and the
// clash says what it announced.
TEST(Readiness, AnotherValueRangeIsNotReadyAndClashes) {
  ReadinessTable t({"r1", "r2", "r3"}, {PeerRole::kRobot, PeerRole::kRobot, PeerRole::kRobot}, 0);
  const ReadyEntry nine{"ride", 10, 9, kHashA};
  ReadySet own{{"ride", nine}};
  t.SetPeer(1, ReadyMessage{{nine}});
  t.SetPeer(2, ReadyMessage{{ReadyEntry{"ride", 10, 16, kHashA}}});
  EXPECT_EQ(t.NotReady(nine, own), (std::vector<std::string>{"r3"}));
  std::string who;
  const auto other = t.Clash(nine, &who);
  ASSERT_TRUE(other.has_value());
  EXPECT_EQ(who, "r3");
  EXPECT_EQ(other->value_bits, 16);
  EXPECT_EQ(other->tasks, 10);
  EXPECT_EQ(other->task_hash, kHashA);
  // Judged for r3's range (the fleet's default) with this robot's own set holding that range
  // too, r2 (which announced 9) is the one not ready.
  const ReadyEntry sixteen{"ride", 10, 16, kHashA};
  EXPECT_EQ(t.NotReady(sixteen, ReadySet{{"ride", sixteen}}), (std::vector<std::string>{"r2"}));
  EXPECT_EQ(t.NotReady(sixteen, own), (std::vector<std::string>{"r1", "r2"}));
  // The reference is this robot's own entry, range included.
  EXPECT_EQ(t.Reference("ride", own)->value_bits, 9);
  t.SetPeer(2, ReadyMessage{{nine}});
  EXPECT_TRUE(t.NotReady(nine, own).empty());
  EXPECT_FALSE(t.Clash(nine, nullptr).has_value());
}

// The checks of a row against the auction's range (issue 24): the range is 2 to the fleet's
// value_bits; values outside it are out_of_range, naming the position and the range, never a
// value.
TEST(SubmissionCheck, TheAuctionsValueRange) {
  AuctionConfig config;
  config.value_bits = 12;
  EXPECT_FALSE(CheckRow(config, 12, {-2048, 2047}, {}).has_value());
  EXPECT_FALSE(CheckRow(config, 9, {-256, 255, 0}, {}).has_value());
  EXPECT_FALSE(CheckRow(config, 2, {-2, 1}, {}).has_value());
  for (int bits : {1, 13, -1}) {
    const auto e = CheckRow(config, bits, {1}, {});
    ASSERT_TRUE(e.has_value()) << bits;
    EXPECT_EQ(e->code, ApiErrorCode::kOutOfRange);
    EXPECT_EQ(e->message, "value_bits " + std::to_string(bits) +
                              " is outside 2..12 (this fleet's [auction] value_bits is the "
                              "ceiling)");
  }
  const auto high = CheckRow(config, 9, {141, 256, 3}, {});
  ASSERT_TRUE(high.has_value());
  EXPECT_EQ(high->code, ApiErrorCode::kOutOfRange);
  EXPECT_EQ(high->message, "value 2 of 3 is outside [-256, 256) (value_bits 9)");
  const auto low = CheckRow(config, 9, {-257}, {});
  ASSERT_TRUE(low.has_value());
  EXPECT_EQ(low->message, "value 1 of 1 is outside [-256, 256) (value_bits 9)");
  EXPECT_EQ(low->message.find("257"), std::string::npos);
  // Derived (0): the values are checked against the ceiling, and only against it.
  EXPECT_FALSE(CheckRow(config, kDerivedValueBits, {-2048, 2047, 0}, {}).has_value());
  const auto wide = CheckRow(config, kDerivedValueBits, {5, 2048}, {});
  ASSERT_TRUE(wide.has_value());
  EXPECT_EQ(wide->code, ApiErrorCode::kOutOfRange);
  EXPECT_EQ(wide->message, "value 2 of 2 is outside [-2048, 2048) (value_bits 12)");
  // Length and names are judged first, as before.
  EXPECT_EQ(CheckRow(config, 99, {}, {})->code, ApiErrorCode::kWrongLength);
}

// The session proposal carries the auction's range as `ell` (and the epsilon schedule derived
// from it), and the fleet's value_bits as the ceiling: two parties that would run one auction
// with different ranges are refused at set-up, naming the field.
TEST(FleetProposal, CarriesTheAuctionsValueRange) {
  AuctionConfig config;  // value_bits 16: the ceiling
  const AuctionJob nine{"ride", 5, 10, 9, kHashA, {}};
  const AuctionJob fleet_default{"ride", 5, 10, 0, kHashA, {}};
  EXPECT_EQ(JobParams(config, nine).ell, 9);
  EXPECT_EQ(JobParams(config, fleet_default).ell, 16);
  auto field = [](const net::SessionProposal& p, const std::string& name) {
    for (const auto& [k, v] : p.params) {
      if (k == name) return v;
    }
    return std::string("(none)");
  };
  const auto order = Robots(10, 0);
  const auto v = FleetVariants(order, config, nine);
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  const auto a = FleetProposal(order, config, nine, *v);
  EXPECT_EQ(field(a, "ell"), "9");
  EXPECT_EQ(field(a, "max_value_bits"), "16");
  AuctionJob sixteen = nine;
  sixteen.value_bits = 16;
  const auto b = FleetProposal(order, config, sixteen, *FleetVariants(order, config, sixteen));
  EXPECT_EQ(field(b, "ell"), "16");
  const net::FieldDifference d = net::FirstDifference(a, b);
  EXPECT_EQ(d.field, "param.ell");
  EXPECT_EQ(d.ours, "9");
  EXPECT_EQ(d.theirs, "16");
  // The same range under a different fleet ceiling is refused too (the [auction] sections
  // differ).
  AuctionConfig wider;
  wider.value_bits = 20;
  const auto c = FleetProposal(order, wider, nine, *FleetVariants(order, wider, nine));
  EXPECT_EQ(net::FirstDifference(a, c).field, "param.max_value_bits");
}


// The service's small records (service_records.h), each alone.
TEST(ServiceRecords, ResultWaitersResolveOnlyTheirAuctionOnce) {
  ResultWaiters w;
  std::vector<std::string> got;
  const uint64_t a1 = w.Add("a", [&](const AuctionResult& r) { got.push_back("a1:" + r.reason); });
  const uint64_t b = w.Add("b", [&](const AuctionResult&) { got.push_back("b"); });
  const uint64_t a2 = w.Add("a", [&](const AuctionResult& r) { got.push_back("a2:" + r.reason); });
  EXPECT_NE(a1, 0u);
  EXPECT_NE(a1, b);
  EXPECT_NE(a2, a1);
  w.Cancel(a2);
  AuctionResult r;
  r.reason = "x";
  auto calls = w.Resolve("a", r);
  EXPECT_TRUE(got.empty()) << "the calls run only when the caller runs them";
  for (auto& c : calls) c();
  EXPECT_EQ(got, std::vector<std::string>{"a1:x"});
  EXPECT_TRUE(w.Resolve("a", r).empty());
  EXPECT_EQ(w.size(), 1u);
  EXPECT_NE(w.NewHandle(), 0u);
}

// The rule for taking a start (start_rules.h), every reason on its own.
// Five robots r0..r4 and one helper h (mesh order: h, r0, .., r4), quorum 3.
StartFacts FiveRobotsAndAHelper() {
  StartFacts f;
  f.ids = {"h", "r0", "r1", "r2", "r3", "r4"};
  f.robot = {false, true, true, true, true, true};
  f.live.assign(6, true);
  f.ready = {false, true, true, true, true, true};
  f.quorum = 3;
  return f;
}

TEST(StartPlan, EveryRobotReadyStartsAtOnceWithTheLinkedHelpers) {
  StartFacts f = FiveRobotsAndAHelper();
  StartPlan p = PlanStart(f);
  EXPECT_TRUE(p.start);
  EXPECT_EQ(p.participants, 0b111111u);
  f.live[0] = false;  // the helper is off: the robots alone
  p = PlanStart(f);
  EXPECT_TRUE(p.start);
  EXPECT_EQ(p.participants, 0b111110u);
  EXPECT_EQ(ParticipantIds(f.ids, p.participants),
            (std::vector<std::string>{"r0", "r1", "r2", "r3", "r4"}));
}

TEST(StartPlan, AbsentRobotsWaitForTheWindowThenTheQuorumStarts) {
  StartFacts f = FiveRobotsAndAHelper();
  f.live[2] = f.ready[2] = false;  // r1 off
  f.ready[5] = false;              // r4 linked, not ready
  StartPlan p = PlanStart(f);
  EXPECT_FALSE(p.start);
  EXPECT_EQ(p.waiting, "gathering: 3 of 5 robots ready");
  f.window_over = true;
  p = PlanStart(f);
  EXPECT_TRUE(p.start);
  EXPECT_EQ(ParticipantIds(f.ids, p.participants),
            (std::vector<std::string>{"h", "r0", "r2", "r3"}));
  f.ready[4] = false;  // 2 of 5: below the quorum, however long it waits
  p = PlanStart(f);
  EXPECT_FALSE(p.start);
  EXPECT_EQ(p.waiting, "below quorum: 2 of 5 robots ready, quorum 3");
}

TEST(StartPlan, ARetryGoesAsSoonAsEveryLinkedSurvivorIsBack) {
  StartFacts f = FiveRobotsAndAHelper();
  f.attempt = 1;
  f.previous = {true, true, true, true, true, false};  // r4 was not in attempt 1
  f.live[3] = f.ready[3] = false;                     // r2 was lost
  f.ready[5] = false;
  StartPlan p = PlanStart(f);
  EXPECT_TRUE(p.start) << p.waiting;
  EXPECT_EQ(ParticipantIds(f.ids, p.participants),
            (std::vector<std::string>{"h", "r0", "r1", "r3"}));
  f.ready[4] = false;  // r3 still linked but not back yet: wait (for the window)
  EXPECT_FALSE(PlanStart(f).start);
  f.window_over = true;  // r3 is stuck: two robots alone are below the quorum
  p = PlanStart(f);
  EXPECT_FALSE(p.start);
  EXPECT_EQ(p.waiting, "below quorum: 2 of 5 robots ready, quorum 3");
  f.quorum = 2;  // with a quorum of 2 (a fleet of 3) the window's end lets them go
  p = PlanStart(f);
  EXPECT_TRUE(p.start);
  EXPECT_EQ(ParticipantIds(f.ids, p.participants), (std::vector<std::string>{"h", "r0", "r1"}));
}

TEST(StartPlan, FewerThanThreeComputingPeersNeverStart) {
  StartFacts f;
  f.ids = {"r0", "r1", "r2"};
  f.robot = {true, true, true};
  f.live = {true, true, false};
  f.ready = {true, true, false};
  f.quorum = 2;
  f.window_over = true;
  const StartPlan p = PlanStart(f);
  EXPECT_FALSE(p.start);
  EXPECT_NE(p.waiting.find("only 2 computing peers"), std::string::npos) << p.waiting;
}

TEST(StartPlan, CommitteeModeNeedsEveryMemberAndAnyNumberOfClients) {
  StartFacts f;
  f.ids = {"h0", "h1", "r0", "r1", "r2", "r3"};
  f.robot = {false, false, true, true, true, true};
  f.member = {true, true, true, false, false, false};  // committee h0, h1, r0
  f.live.assign(6, true);
  f.ready = {false, false, true, true, false, false};
  f.quorum = 3;  // committee mode: the members needed (every one of the 3)
  f.window_over = true;
  StartPlan p = PlanStart(f);
  EXPECT_TRUE(p.start) << p.waiting;
  EXPECT_EQ(ParticipantIds(f.ids, p.participants),
            (std::vector<std::string>{"h0", "h1", "r0", "r1"}));
  f.live[1] = false;
  p = PlanStart(f);
  EXPECT_FALSE(p.start);
  EXPECT_EQ(p.waiting, "committee member h1 is not linked (2 of 3 members, 3 needed)");
  f.live[1] = true;
  f.ready[2] = false;  // a member robot that has not submitted
  EXPECT_EQ(PlanStart(f).waiting, "committee member r0 is not ready (2 of 3 members, 3 needed)");
}

// A committee that lists more members than it needs (committee_quorum 3 of 5): one member
// off, it waits for the window and then computes with the other four.
TEST(StartPlan, ACommitteeQuorumComputesWithAMemberOff) {
  StartFacts f;
  f.ids = {"h0", "h1", "h2", "h3", "h4", "r0", "r1"};
  f.robot = {false, false, false, false, false, true, true};
  f.member = {true, true, true, true, true, false, false};
  f.live = {true, true, false, true, true, true, true};
  f.ready = {false, false, false, false, false, true, true};
  f.quorum = 3;
  StartPlan p = PlanStart(f);
  EXPECT_FALSE(p.start);
  EXPECT_EQ(p.waiting, "gathering: 2 of 2 robots ready, 4 of 5 members") << "waits for h2";
  f.window_over = true;
  p = PlanStart(f);
  EXPECT_TRUE(p.start) << p.waiting;
  EXPECT_EQ(ParticipantIds(f.ids, p.participants),
            (std::vector<std::string>{"h0", "h1", "h3", "h4", "r0", "r1"}));
  f.live[3] = f.live[4] = false;  // two of five: below the three needed
  EXPECT_EQ(PlanStart(f).waiting,
            "committee member h2 is not linked (2 of 5 members, 3 needed)");
}

TEST(StartRules, EveryReasonToDecline) {
  const StartMessage st{"a1", 7, 3, 9, kHashA};
  StartView waiting;
  waiting.live = waiting.waiting = true;
  waiting.tasks = 3;
  waiting.task_hash = kHashA;
  waiting.value_bits = 9;
  EXPECT_EQ(StartRefusal(st, waiting, true, false, "", 16), "");
  EXPECT_EQ(StartRefusal(st, waiting, true, true, "", 16), "this daemon is stopping");
  EXPECT_EQ(StartRefusal(st, waiting, true, false, "robot-03", 16),
            "its link to robot-03 is down");
  StartView v = waiting;
  v.waiting = false;
  EXPECT_EQ(StartRefusal(st, v, true, false, "", 16), "it has already started here");
  v = waiting;
  v.task_hash = kHashB;
  EXPECT_EQ(StartRefusal(st, v, true, false, "", 16), "another task list");
  v = waiting;
  v.tasks = 4;
  EXPECT_EQ(StartRefusal(st, v, true, false, "", 16), "another task list");
  v = waiting;
  v.value_bits = kDerivedValueBits;
  EXPECT_EQ(StartRefusal(st, v, true, false, "", 16),
            "another value range (value_bits 9, here derived)");
  EXPECT_EQ(StartRefusal(st, StartView{}, true, false, "", 16), "no submission (withdrawn)");
  StartView ended;
  ended.ended = true;
  EXPECT_EQ(StartRefusal(st, ended, true, false, "", 16),
            "it has already ended here (e.g. its submit timeout passed)");
  // A helper: anything it has not seen, within the ceiling.
  EXPECT_EQ(StartRefusal(st, StartView{}, false, false, "", 16), "");
  EXPECT_EQ(StartRefusal(st, ended, false, false, "", 16), "it has already started or ended here");
  EXPECT_EQ(StartRefusal(st, waiting, false, false, "", 16),
            "it has already started or ended here");
  EXPECT_EQ(StartRefusal(st, StartView{}, false, false, "", 8),
            "value_bits 9 is above this fleet's 8");
  const StartMessage derived{"a1", 7, 3, kDerivedValueBits, kHashA, 0, 1};
  EXPECT_EQ(StartRefusal(derived, StartView{}, false, false, "", 8), "");
}

TEST(ServiceRecords, ResultStoreKeepsFinalsForTheirTimeAndCount) {
  using namespace std::chrono_literals;
  ResultStore store;
  const auto t0 = ResultStore::Clock::now();
  std::vector<std::string> got;
  store.waiters().Add("a", [&](const AuctionResult& r) { got.push_back(r.reason); });
  AuctionResult a;
  a.state = AuctionResult::State::kAborted;
  a.reason = "first";
  for (auto& call : store.Put("a", a, t0)) call();
  EXPECT_EQ(got, std::vector<std::string>{"first"});
  AuctionResult again = a;
  again.reason = "second";
  EXPECT_TRUE(store.Put("a", again, t0 + 1s).empty());  // an auction ends once
  ASSERT_NE(store.Find("a"), nullptr);
  EXPECT_EQ(store.Find("a")->reason, "first");
  EXPECT_EQ(store.Find("b"), nullptr);
  (void)store.Put("b", AuctionResult{}, t0 + 2s);
  (void)store.Put("c", AuctionResult{}, t0 + 3s);
  store.Expire(t0 + 4s, 10s, 2);  // a is the oldest beyond the count
  EXPECT_EQ(store.Find("a"), nullptr);
  EXPECT_NE(store.Find("b"), nullptr);
  store.Expire(t0 + 12500ms, 10s, 2);  // b is older than keep
  EXPECT_EQ(store.Find("b"), nullptr);
  EXPECT_NE(store.Find("c"), nullptr);
  EXPECT_EQ(store.size(), 1u);
}

TEST(ServiceRecords, UsedIdsKeepTheLatestOnly) {
  UsedIds ids(3);
  for (const char* id : {"a", "b", "c", "b"}) ids.Remember(id);
  EXPECT_TRUE(ids.Contains("a"));
  EXPECT_EQ(ids.size(), 3u);
  ids.Remember("d");  // a is the oldest
  EXPECT_FALSE(ids.Contains("a"));
  EXPECT_TRUE(ids.Contains("b") && ids.Contains("c") && ids.Contains("d"));
  EXPECT_EQ(ids.size(), 3u);
}

TEST(ServiceRecords, DeclineLogNamesTheFirstAndIsBounded) {
  DeclineLog log(2);
  std::string who;
  EXPECT_FALSE(log.Declined(7, &who));
  log.Record(7, "robot-02");
  log.Record(7, "robot-03");
  EXPECT_TRUE(log.Declined(7, &who));
  EXPECT_EQ(who, "robot-02");
  log.Record(8, "robot-04");  // 7's first record goes
  EXPECT_TRUE(log.Declined(7, &who));
  EXPECT_EQ(who, "robot-03");
  EXPECT_TRUE(log.Declined(8));
  EXPECT_EQ(log.size(), 2u);
}

}  // namespace
}  // namespace privauctiond
