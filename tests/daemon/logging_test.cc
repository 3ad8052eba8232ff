// The daemon's logger: journal detection, the field prefix, the journal sink's entries, levels.
#include "privauctiond/logging.h"

#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>  // SPDLOG_LOGGER_INFO
#include <sys/stat.h>
#include <unistd.h>

namespace privauctiond {
namespace {

TEST(LoggingTest, FieldPrefixRoundTrips) {
  LogFields f;
  EXPECT_EQ(FieldPrefix(f), "");
  f.auction = "a7";
  EXPECT_EQ(FieldPrefix(f), "[auction=a7] ");
  f.peer = "robot-02";
  f.round = 12;
  EXPECT_EQ(FieldPrefix(f), "[auction=a7 peer=robot-02 round=12] ");
  const ParsedFields p = ParseFieldPrefix(FieldPrefix(f) + "timeout 5s");
  EXPECT_EQ(p.auction, "a7");
  EXPECT_EQ(p.peer, "robot-02");
  EXPECT_EQ(p.round, "12");
  EXPECT_EQ(ParseFieldPrefix("[peer=robot-03] link down").peer, "robot-03");
  // Not our prefix: no fields.
  EXPECT_EQ(ParseFieldPrefix("[x=1] y").auction, "");
  EXPECT_EQ(ParseFieldPrefix("[auction=a1 junk] y").auction, "");
  EXPECT_EQ(ParseFieldPrefix("[auction=a1").auction, "");
  EXPECT_EQ(ParseFieldPrefix("plain line").auction, "");
}

TEST(LoggingTest, JournalStreamMustMatchTheFd) {
  char path[] = "/tmp/privauctiond-log-XXXXXX";
  const int fd = ::mkstemp(path);
  ASSERT_GE(fd, 0);
  struct stat st {};
  ASSERT_EQ(::fstat(fd, &st), 0);
  const std::string good = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  EXPECT_TRUE(FdIsJournalStream(good.c_str(), fd));
  EXPECT_FALSE(FdIsJournalStream((good + "1").c_str(), fd));
  EXPECT_FALSE(FdIsJournalStream((good + "x").c_str(), fd));
  EXPECT_FALSE(FdIsJournalStream("", fd));
  EXPECT_FALSE(FdIsJournalStream("garbage", fd));
  EXPECT_FALSE(FdIsJournalStream(nullptr, fd));
  ::close(fd);
  ::unlink(path);
}

struct Entry {
  std::vector<std::string> items;
  bool Has(const std::string& item) const {
    for (const auto& i : items) {
      if (i == item) return true;
    }
    return false;
  }
};

// Journal options whose entries land in *sent instead of the journal.
LoggerOptions CapturingJournal(std::vector<Entry>* sent) {
  LoggerOptions o;
  o.journal = true;
  o.journal_send = [sent](const struct iovec* iov, int n) {
    Entry e;
    for (int i = 0; i < n; ++i) e.items.emplace_back(static_cast<const char*>(iov[i].iov_base), iov[i].iov_len);
    sent->push_back(std::move(e));
    return 0;
  };
  return o;
}

TEST(LoggingTest, JournalSinkSendsFields) {
  std::vector<Entry> sent;
  auto log = MakeLogger(CapturingJournal(&sent));
  ASSERT_TRUE(log.ok()) << log.status().message();
  LogFields f;
  f.auction = "a7";
  f.peer = "robot-02";
  LogWith(**log, spdlog::level::warn, f, "link down: {}", "heartbeat timeout");
  (*log)->info("started");
  (*log)->debug("not at info");
  ASSERT_EQ(sent.size(), 2u);
  EXPECT_TRUE(sent[0].Has("MESSAGE=[auction=a7 peer=robot-02] link down: heartbeat timeout"));
  EXPECT_TRUE(sent[0].Has("PRIORITY=4"));
  EXPECT_TRUE(sent[0].Has("SYSLOG_IDENTIFIER=privauctiond"));
  EXPECT_TRUE(sent[0].Has("AUCTION_ID=a7"));
  EXPECT_TRUE(sent[0].Has("PEER_ID=robot-02"));
  EXPECT_TRUE(sent[1].Has("MESSAGE=started"));
  EXPECT_TRUE(sent[1].Has("PRIORITY=6"));
  EXPECT_EQ(sent[1].items.size(), 3u);  // no fields, and no code location of the sink's own
  // The caller's location when the call has one (SPDLOG_LOGGER_* macros).
  SPDLOG_LOGGER_INFO(*log, "located");
  ASSERT_EQ(sent.size(), 3u);
  EXPECT_TRUE(sent[2].Has("CODE_FILE=" + std::string(__FILE__))) << sent[2].items[3];
  EXPECT_TRUE(sent[2].Has("CODE_LINE=" + std::to_string(__LINE__ - 3)));
  sent.pop_back();
  // The level changes at run time.
  ASSERT_TRUE(SetLogLevel(**log, "debug").ok());
  (*log)->debug("now at debug");
  ASSERT_EQ(sent.size(), 3u);
  EXPECT_TRUE(sent[2].Has("PRIORITY=7"));
  ASSERT_TRUE(SetLogLevel(**log, "error").ok());
  (*log)->warn("below error");
  EXPECT_EQ(sent.size(), 3u);
  EXPECT_FALSE(SetLogLevel(**log, "loud").ok());
}

TEST(LoggingTest, LineSubjectBecomesAField) {
  ParsedFields f = ParseLineFields("auction a7: started (session 1f; 3 robots)");
  EXPECT_EQ(f.auction, "a7");
  EXPECT_EQ(f.peer, "");
  f = ParseLineFields("peer robot-02: link up (dialed 10.0.0.2:7300)");
  EXPECT_EQ(f.peer, "robot-02");
  EXPECT_EQ(f.auction, "");
  // The prefix wins; the subject fills what the prefix leaves out.
  f = ParseLineFields("[auction=a7] peer robot-03: declined");
  EXPECT_EQ(f.auction, "a7");
  EXPECT_EQ(f.peer, "robot-03");
  f = ParseLineFields("[auction=a7] auction b8: odd");
  EXPECT_EQ(f.auction, "a7");
  // Not a subject: no colon, an empty id, spaces or brackets in the id, another word.
  for (const char* line : {"auction a7 started", "auction : x", "auction a b: x",
                           "auction [a]: x", "auctions a7: x", "peer", "auction a7:x",
                           "api: listening on /run/privauctiond/api.sock"}) {
    f = ParseLineFields(line);
    EXPECT_EQ(f.auction, "") << line;
    EXPECT_EQ(f.peer, "") << line;
  }
}

TEST(LoggingTest, JournalEntryOfAnUnprefixedLineCarriesItsSubject) {
  std::vector<Entry> sent;
  auto log = MakeLogger(CapturingJournal(&sent));
  ASSERT_TRUE(log.ok()) << log.status().message();
  (*log)->info("auction s1: finished ({} rounds)", 12);
  (*log)->warn("peer robot-03: link down: {}", "peer closed the connection");
  ASSERT_EQ(sent.size(), 2u);
  EXPECT_TRUE(sent[0].Has("AUCTION_ID=s1"));
  EXPECT_TRUE(sent[1].Has("PEER_ID=robot-03"));
  EXPECT_TRUE(sent[1].Has("MESSAGE=peer robot-03: link down: peer closed the connection"));
}

TEST(LoggingTest, StderrWhenNotTheJournal) {
  LoggerOptions o;
  o.journal = false;
  auto log = MakeLogger(o);
  ASSERT_TRUE(log.ok());
  testing::internal::CaptureStderr();
  LogWith(**log, spdlog::level::info, LogFields::Auction("a9"), "auction {} finished", "a9");
  (*log)->flush();
  const std::string out = testing::internal::GetCapturedStderr();
  EXPECT_NE(out.find("info  [auction=a9] auction a9 finished"), std::string::npos) << out;
}

TEST(LoggingTest, DetectsFromTheEnvironment) {
  // Whatever fd 2 is in this test run, JOURNAL_STREAM naming another inode means stderr.
  ::setenv("JOURNAL_STREAM", "1:1", 1);
  LoggerOptions o;
  bool called = false;
  o.journal_send = [&called](const struct iovec*, int) { called = true; return 0; };
  auto log = MakeLogger(o);
  ASSERT_TRUE(log.ok());
  testing::internal::CaptureStderr();
  (*log)->info("x");
  (*log)->flush();
  testing::internal::GetCapturedStderr();
  EXPECT_FALSE(called);
  ::unsetenv("JOURNAL_STREAM");
  LoggerOptions chatty;
  chatty.level = "chatty";
  EXPECT_FALSE(MakeLogger(chatty).ok());
}

}  // namespace
}  // namespace privauctiond
