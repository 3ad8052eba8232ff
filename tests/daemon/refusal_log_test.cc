// refusal_log.h alone: no sockets, no timer; time is a fake steady_clock value the test moves.
// The lines are the ones tls_mesh_test's RefusalLog.* wait for on a real mesh.
#include "privauctiond/net/refusal_log.h"

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

#include "privauction/testkit/captured_log.h"

namespace privauctiond::net {
namespace {

using privauction::testkit::CapturedLog;
using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = RefusalLog::Clock;

const Clock::time_point kT0 = Clock::time_point{} + std::chrono::hours(1);

// The logger's lines so far as "LEVEL MESSAGE".
std::vector<std::string> Lines(const CapturedLog& log) {
  std::vector<std::string> out;
  for (auto line : log.sink->last_formatted()) {
    while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
    out.push_back(line);
  }
  return out;
}

struct Fixture {
  explicit Fixture(milliseconds interval, int max_addresses = 256)
      : refusals(interval, max_addresses, log.logger) {
    log.sink->set_pattern("%l %v");
  }
  CapturedLog log;
  RefusalLog refusals;
};

TEST(RefusalLogUnit, FirstRefusalIsLoggedTheNextCountedAndTheIntervalEndGivesTheCount) {
  Fixture f(seconds(60));
  EXPECT_FALSE(f.refusals.NextDeadline().has_value());
  f.refusals.Refused("10.0.0.1", "10.0.0.1:40001", "TLS handshake failed", kT0);
  EXPECT_EQ(Lines(f.log),
            std::vector<std::string>{
                "warning connection from 10.0.0.1:40001 refused: TLS handshake failed"});
  ASSERT_TRUE(f.refusals.NextDeadline().has_value());
  EXPECT_EQ(*f.refusals.NextDeadline(), kT0 + seconds(60));

  f.refusals.Refused("10.0.0.1", "10.0.0.1:40002", "TLS handshake failed", kT0 + seconds(1));
  f.refusals.Refused("10.0.0.1", "10.0.0.1:40003", "handshake slot taken by a newer connection",
                     kT0 + seconds(2));
  EXPECT_EQ(Lines(f.log).size(), 1u);                        // counted, not logged
  EXPECT_EQ(*f.refusals.NextDeadline(), kT0 + seconds(60));  // the interval does not move

  f.refusals.EndIntervals(kT0 + seconds(59), /*all=*/false);  // not over yet
  EXPECT_EQ(Lines(f.log).size(), 1u);
  f.refusals.EndIntervals(kT0 + seconds(60), /*all=*/false);
  EXPECT_EQ(Lines(f.log),
            (std::vector<std::string>{
                "warning connection from 10.0.0.1:40001 refused: TLS handshake failed",
                "warning connection from 10.0.0.1: 2 more refused in the last 60 s (last: "
                "handshake slot taken by a newer connection)"}));
  EXPECT_FALSE(f.refusals.NextDeadline().has_value());

  // The interval is over: the next refusal from that address is logged again.
  f.refusals.Refused("10.0.0.1", "10.0.0.1:40004", "TLS handshake failed", kT0 + seconds(61));
  ASSERT_EQ(Lines(f.log).size(), 3u);
  EXPECT_EQ(Lines(f.log)[2],
            "warning connection from 10.0.0.1:40004 refused: TLS handshake failed");
  EXPECT_EQ(*f.refusals.NextDeadline(), kT0 + seconds(121));
}

TEST(RefusalLogUnit, AnIntervalWithNoMoreRefusalsEndsWithoutALine) {
  Fixture f(milliseconds(1500));
  f.refusals.Refused("10.0.0.1", "10.0.0.1:1", "r", kT0);
  EXPECT_EQ(*f.refusals.NextDeadline(), kT0 + milliseconds(1500));
  f.refusals.EndIntervals(kT0 + milliseconds(1500), /*all=*/false);
  EXPECT_EQ(Lines(f.log).size(), 1u);
  EXPECT_FALSE(f.refusals.NextDeadline().has_value());
}

TEST(RefusalLogUnit, ALateTimerIsMadeUpForByTheNextRefusal) {
  Fixture f(milliseconds(1500));
  f.refusals.Refused("10.0.0.1", "10.0.0.1:1", "first", kT0);
  f.refusals.Refused("10.0.0.1", "10.0.0.1:2", "second", kT0 + milliseconds(10));
  // No EndIntervals: the interval is over when the next refusal comes.
  f.refusals.Refused("10.0.0.1", "10.0.0.1:3", "third", kT0 + milliseconds(1500));
  EXPECT_EQ(Lines(f.log),
            (std::vector<std::string>{
                "warning connection from 10.0.0.1:1 refused: first",
                "warning connection from 10.0.0.1: 1 more refused in the last 1500 ms (last: "
                "second)",
                "warning connection from 10.0.0.1:3 refused: third"}));
  EXPECT_EQ(*f.refusals.NextDeadline(), kT0 + milliseconds(3000));
}

TEST(RefusalLogUnit, BeyondTheAddressBoundTheOthersShareOneLine) {
  Fixture f(seconds(60), /*max_addresses=*/2);
  f.refusals.Refused("10.0.0.1", "10.0.0.1:1", "r1", kT0);
  f.refusals.Refused("10.0.0.2", "10.0.0.2:1", "r2", kT0 + seconds(1));
  f.refusals.Refused("10.0.0.2", "10.0.0.2:2", "r2b", kT0 + seconds(2));
  // Both tracked addresses are inside their intervals: 10.0.0.3 and .4 are only counted.
  f.refusals.Refused("10.0.0.3", "10.0.0.3:1", "r3", kT0 + seconds(3));
  f.refusals.Refused("10.0.0.4", "10.0.0.4:1", "r4", kT0 + seconds(4));
  f.refusals.Refused("10.0.0.4", "10.0.0.4:2", "r4b", kT0 + seconds(5));
  EXPECT_EQ(Lines(f.log),
            (std::vector<std::string>{"warning connection from 10.0.0.1:1 refused: r1",
                                      "warning connection from 10.0.0.2:1 refused: r2"}));
  EXPECT_EQ(*f.refusals.NextDeadline(), kT0 + seconds(60));

  f.refusals.EndIntervals(kT0 + seconds(10), /*all=*/true);  // as on Stop
  EXPECT_EQ(Lines(f.log),
            (std::vector<std::string>{
                "warning connection from 10.0.0.1:1 refused: r1",
                "warning connection from 10.0.0.2:1 refused: r2",
                "warning connection from 10.0.0.2: 1 more refused in the last 60 s (last: r2b)",
                "warning connections from more than 2 addresses at once: 3 refused from the others "
                "in the last 60 s (last: from 10.0.0.4:2: r4b)"}));
  EXPECT_FALSE(f.refusals.NextDeadline().has_value());
}

TEST(RefusalLogUnit, TheSharedIntervalEndsOnItsOwnClock) {
  Fixture f(seconds(60), /*max_addresses=*/1);
  f.refusals.Refused("10.0.0.1", "10.0.0.1:1", "r1", kT0);
  f.refusals.Refused("10.0.0.2", "10.0.0.2:1", "r2", kT0 + seconds(30));  // shared, from +30 s
  EXPECT_EQ(*f.refusals.NextDeadline(), kT0 + seconds(60));
  f.refusals.EndIntervals(kT0 + seconds(60), /*all=*/false);  // 10.0.0.1's only
  EXPECT_EQ(Lines(f.log).size(), 1u);
  EXPECT_EQ(*f.refusals.NextDeadline(), kT0 + seconds(90));
  f.refusals.EndIntervals(kT0 + seconds(90), /*all=*/false);
  ASSERT_EQ(Lines(f.log).size(), 2u);
  EXPECT_EQ(Lines(f.log)[1],
            "warning connections from more than 1 addresses at once: 1 refused from the others in "
            "the last 60 s (last: from 10.0.0.2:1: r2)");
}

TEST(RefusalLogUnit, AnAddressWhoseIntervalIsOverMakesRoomForANewOne) {
  Fixture f(seconds(60), /*max_addresses=*/1);
  f.refusals.Refused("10.0.0.1", "10.0.0.1:1", "r1", kT0);
  f.refusals.Refused("10.0.0.1", "10.0.0.1:2", "r1b", kT0 + seconds(1));
  f.refusals.Refused("10.0.0.2", "10.0.0.2:1", "r2", kT0 + seconds(60));
  EXPECT_EQ(Lines(f.log),
            (std::vector<std::string>{
                "warning connection from 10.0.0.1:1 refused: r1",
                "warning connection from 10.0.0.1: 1 more refused in the last 60 s (last: r1b)",
                "warning connection from 10.0.0.2:1 refused: r2"}));
}

TEST(RefusalLogUnit, AtLeastOneAddressIsTracked) {
  Fixture f(seconds(60), /*max_addresses=*/0);
  f.refusals.Refused("10.0.0.1", "10.0.0.1:1", "r1", kT0);
  f.refusals.Refused("10.0.0.2", "10.0.0.2:1", "r2", kT0);
  f.refusals.EndIntervals(kT0, /*all=*/true);
  EXPECT_EQ(Lines(f.log),
            (std::vector<std::string>{
                "warning connection from 10.0.0.1:1 refused: r1",
                "warning connections from more than 1 addresses at once: 1 refused from the others "
                "in the last 60 s (last: from 10.0.0.2:1: r2)"}));
}

TEST(RefusalLogUnit, AZeroIntervalLogsEveryRefusal) {
  Fixture f(milliseconds(0));
  for (int i = 1; i <= 3; ++i) {
    f.refusals.Refused("10.0.0.1", "10.0.0.1:" + std::to_string(i), "r", kT0);
  }
  EXPECT_EQ(Lines(f.log),
            (std::vector<std::string>{"warning connection from 10.0.0.1:1 refused: r",
                                      "warning connection from 10.0.0.1:2 refused: r",
                                      "warning connection from 10.0.0.1:3 refused: r"}));
}

}  // namespace
}  // namespace privauctiond::net
