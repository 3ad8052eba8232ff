// The mailbox behind every transport: parking, deadlines, aborts, and the bounds on what one
// sender can make it hold (issue 23: a hostile but authenticated peer); the abort payload.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "privauction/committee.h"
#include "privauction/mailbox.h"
#include "privauction/wire.h"

namespace privauction {
namespace {

using namespace std::chrono_literals;

Frame Data(uint64_t session, uint64_t step, int from, Bytes payload = {}) {
  return Frame{FrameType::kData, session, step, from, std::move(payload)};
}
Frame Abort(uint64_t session, int from, const AbortInfo& info) {
  return Frame{FrameType::kAbort, session, 0, from, EncodeAbort(info)};
}

TEST(Mailbox, ParksEarlyFramesAndHonoursDeadline) {
  Mailbox box(3);
  ASSERT_TRUE(box.Deliver(Data(9, 5, 1, Bytes{1, 2, 3})).ok());
  ASSERT_TRUE(box.Deliver(Data(9, 5, 1, Bytes{7})).ok());  // duplicate key: dropped
  EXPECT_EQ(box.duplicates(), 1u);
  auto early = box.Take(1, 9, 5, Clock::now() + 10ms);
  ASSERT_TRUE(early.ok());
  EXPECT_EQ(*early, (Bytes{1, 2, 3}));
  const auto t0 = Clock::now();
  auto late = box.Take(2, 9, 6, Clock::now() + 50ms);
  EXPECT_EQ(late.status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_GE(Clock::now() - t0, 50ms);
}

TEST(Mailbox, AbortFrameWakesAWaitingReceiver) {
  Mailbox box(3);
  std::thread sender([&] {
    std::this_thread::sleep_for(20ms);
    EXPECT_TRUE(box.Deliver(Abort(4, 2, AbortInfo{4, 11, 2, StatusCode::kDeadlineExceeded, 2})).ok());
  });
  const auto t0 = Clock::now();
  auto r = box.Take(1, 4, 12, Clock::now() + 5s);
  sender.join();
  ASSERT_EQ(r.status().code(), StatusCode::kAborted);
  EXPECT_EQ(r.status().abort_info()->step, 11u);
  EXPECT_EQ(r.status().abort_info()->culprit, 2);
  EXPECT_EQ(r.status().abort_info()->reporter, 2);
  EXPECT_LT(Clock::now() - t0, 2s);
}

TEST(Mailbox, BoundsWhatOneSenderCanParkInBytesWithAPerFrameCharge) {
  const uint64_t k = kParkedFrameOverhead;
  Mailbox box(3, 2 * k + 100);
  EXPECT_TRUE(box.Deliver(Data(1, 0, 1, Bytes(60, 0))).ok());
  EXPECT_TRUE(box.Deliver(Data(1, 1, 1, Bytes(40, 0))).ok());  // 2k + 100: at the bound
  const Status over = box.Deliver(Data(1, 2, 1));               // an empty frame costs k too
  EXPECT_EQ(over.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(over.message().find("parked from this peer"), std::string::npos) << over.message();
  EXPECT_TRUE(box.Deliver(Data(1, 1, 2, Bytes(50, 0))).ok());  // another sender
  EXPECT_EQ(box.parked_bytes(1), 2 * k + 100);
  // Taking a frame frees its charge; ending a session frees the rest.
  ASSERT_TRUE(box.Take(1, 1, 0, Clock::now() + 10ms).ok());
  EXPECT_EQ(box.parked_bytes(1), k + 40);
  box.EndSession(1);
  EXPECT_EQ(box.parked_bytes(1), 0u);
  EXPECT_EQ(box.parked_bytes(2), 0u);
  EXPECT_TRUE(box.Deliver(Abort(2, 1, AbortInfo{2, 3, 0, StatusCode::kDataLoss, 1})).ok());
  EXPECT_EQ(box.parked_bytes(1), k + kAbortPayloadBytes);
  box.DropSender(1);
  EXPECT_EQ(box.parked_bytes(1), 0u);
  EXPECT_TRUE(box.CollectAborts(2, 0, Clock::now()).empty());
}

TEST(Mailbox, FloodOfEmptyFramesIsBoundedInFrames) {
  // Before: only payload bytes counted, so millions of empty frames for distinct sessions
  // grew a daemon by hundreds of MB without ever passing the byte bound.
  MailboxLimits l = MailboxLimits::ForPeers(uint64_t{256} << 20);
  Mailbox box(3, l);
  size_t refused_at = 0;
  for (size_t i = 0; i < 100000; ++i) {
    if (!box.Deliver(Data(7, 1 + i, 1)).ok()) {
      refused_at = i;
      break;
    }
  }
  EXPECT_EQ(refused_at, l.frames_per_sender);
  EXPECT_EQ(box.parked_frames(1), l.frames_per_sender);
  EXPECT_LE(box.parked_bytes(1), l.frames_per_sender * kParkedFrameOverhead);
}

TEST(Mailbox, DistinctSessionsPerSenderAreBounded) {
  MailboxLimits l = MailboxLimits::ForPeers(uint64_t{256} << 20);
  Mailbox box(3, l);
  for (uint64_t s = 0; s < l.sessions_per_sender; ++s) {
    EXPECT_TRUE(box.Deliver(Data(100 + s, 1, 1)).ok());
  }
  const Status st = box.Deliver(Data(999, 1, 1));
  EXPECT_EQ(st.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(st.message().find("sessions"), std::string::npos) << st.message();
  EXPECT_TRUE(box.Deliver(Data(999, 1, 2)).ok());  // another sender has its own bound
}

TEST(Mailbox, FarFutureStepsAreRefusedReservedStepsAreNot) {
  MailboxLimits l = MailboxLimits::ForPeers(uint64_t{256} << 20);
  Mailbox box(3, l);
  EXPECT_TRUE(box.Deliver(Data(5, l.step_window, 1)).ok());
  EXPECT_EQ(box.Deliver(Data(5, l.step_window + 1, 1)).code(), StatusCode::kResourceExhausted);
  EXPECT_TRUE(box.Deliver(Data(5, kClientOutputStep, 1)).ok());  // committee client's step
  // The window moves with the receiver.
  (void)box.Take(2, 5, 1000, Clock::now());
  EXPECT_TRUE(box.Deliver(Data(5, 1000 + l.step_window, 1)).ok());
  EXPECT_EQ(box.Deliver(Data(5, ~uint64_t{0} >> 1, 1)).code(), StatusCode::kResourceExhausted);
}

TEST(Mailbox, ANewSessionDropsWhatOtherSessionsLeftParked) {
  Mailbox box(3, MailboxLimits::ForPeers(uint64_t{256} << 20));
  ASSERT_TRUE(box.Deliver(Data(1, 3, 1, Bytes(10, 1))).ok());
  ASSERT_TRUE(box.Deliver(Data(2, 1, 1, Bytes(10, 2))).ok());
  ASSERT_TRUE(box.Deliver(Data(1, kClientOutputStep, 2, Bytes(4, 3))).ok());
  ASSERT_TRUE(box.Take(1, 2, 1, Clock::now()).ok());  // session 2 starts here
  EXPECT_EQ(box.parked(), 1u);                         // session 1's step 3 is gone
  EXPECT_EQ(box.parked_bytes(1), 0u);
  EXPECT_TRUE(box.Take(2, 1, kClientOutputStep, Clock::now()).ok());  // reserved steps stay
}

TEST(Mailbox, OutOfRangeAbortsAreRefusedOnArrival) {
  // Before: culprit 0x7fffffff was adopted as is and indexed the daemon's party tables
  // (SIGSEGV in every daemon of the session).
  Mailbox box(3);
  Bytes bad = EncodeAbort(AbortInfo{4, 0, 0x7fffffff, StatusCode::kUnavailable, 1});
  const Status st = box.Deliver(Frame{FrameType::kAbort, 4, 0, 1, bad});
  EXPECT_EQ(st.code(), StatusCode::kDataLoss);
  EXPECT_NE(st.message().find("culprit 2147483647"), std::string::npos) << st.message();
  EXPECT_FALSE(box.Deliver(Abort(4, 1, AbortInfo{4, 0, -2, StatusCode::kUnavailable, 1})).ok());
  EXPECT_FALSE(box.Deliver(Abort(4, 1, AbortInfo{4, 0, 1, StatusCode::kUnavailable, 3})).ok());
  EXPECT_FALSE(box.Deliver(Abort(4, 1, AbortInfo{4, 0, 1, StatusCode::kOk, 1})).ok());
  EXPECT_FALSE(box.Deliver(Frame{FrameType::kAbort, 4, 0, 1, Bytes{1, 2, 3}}).ok());
  EXPECT_FALSE(box.Deliver(Data(4, 1, 3)).ok());  // sender outside the parties
  EXPECT_EQ(box.abort_entries(), 0u);
  auto r = box.Take(0, 4, 1, Clock::now() + 10ms);
  EXPECT_EQ(r.status().code(), StatusCode::kDeadlineExceeded);  // nothing adopted
}

TEST(Mailbox, AbortsAreCappedPerSessionAndPerSender) {
  Mailbox box(3);
  // Per session: at most parties + 1 distinct announcements from one sender.
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(box.Deliver(Abort(9, 1, AbortInfo{9, uint64_t(100 - i), 0, StatusCode::kUnavailable, 1})).ok());
  }
  EXPECT_EQ(box.Deliver(Abort(9, 1, AbortInfo{9, 1, 0, StatusCode::kUnavailable, 1})).code(),
            StatusCode::kResourceExhausted);
  // Per sender: aborts of at most 8 sessions; the oldest go.
  for (uint64_t s = 10; s < 1010; ++s) {
    ASSERT_TRUE(box.Deliver(Abort(s, 2, AbortInfo{s, 1, 0, StatusCode::kUnavailable, 2})).ok());
  }
  EXPECT_EQ(box.abort_entries(), 4u + 8u);
  EXPECT_TRUE(box.CollectAborts(10, 0, Clock::now()).empty());
  EXPECT_EQ(box.CollectAborts(1009, 0, Clock::now()).size(), 1u);
  EXPECT_LE(box.parked_bytes(2), 8 * (kParkedFrameOverhead + kAbortPayloadBytes));
}

TEST(Mailbox, DropsARepeatedAbortButKeepsANewAnnouncement) {
  // A peer sends its latest abort again whenever a link comes up: the repeat is dropped. A
  // party that learns of an earlier abort announces that one too, and it must be kept.
  Mailbox box(3);
  const AbortInfo abort{4, 11, 2, StatusCode::kDeadlineExceeded, 2};
  const AbortInfo earlier{4, 11, 1, StatusCode::kUnavailable, 0};
  EXPECT_TRUE(box.Deliver(Abort(4, 2, abort)).ok());
  EXPECT_TRUE(box.Deliver(Abort(4, 2, abort)).ok());
  EXPECT_EQ(box.duplicates(), 1u);
  EXPECT_EQ(box.parked_bytes(2), kAbortPayloadBytes + kParkedFrameOverhead);
  EXPECT_TRUE(box.Deliver(Abort(4, 2, earlier)).ok());  // a new announcement
  EXPECT_TRUE(box.Deliver(Abort(4, 1, abort)).ok());    // another sender
  EXPECT_TRUE(box.Deliver(Abort(5, 2, abort)).ok());    // another session
  EXPECT_EQ(box.duplicates(), 1u);
  const auto got = box.CollectAborts(4, 0, Clock::now());
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[1].second, EncodeAbort(earlier));
}

TEST(Mailbox, LinkLossDropsOtherSessionsDataButKeepsTheRunningSessionAndAborts) {
  Mailbox box(3, MailboxLimits::ForPeers(uint64_t{256} << 20));
  (void)box.Take(2, 1, 1, Clock::now());  // this party runs session 1
  ASSERT_TRUE(box.Deliver(Data(1, 3, 1, Bytes(10, 1))).ok());   // its last frame, then gone
  ASSERT_TRUE(box.Deliver(Data(9, 3, 1, Bytes(10, 1))).ok());   // a session not running here
  ASSERT_TRUE(box.Deliver(Data(9, kClientOutputStep, 1, Bytes(4, 1))).ok());
  ASSERT_TRUE(box.Deliver(Data(0, ~uint64_t{0} - 0xff, 1, Bytes(4, 1))).ok());  // a proposal
  ASSERT_TRUE(box.Deliver(Abort(1, 1, AbortInfo{1, 2, 1, StatusCode::kUnavailable, 1})).ok());
  box.DropSenderData(1);
  EXPECT_EQ(box.parked(), 2u);  // the proposal went: the peer's next link sends a fresh one
  EXPECT_TRUE(box.Take(1, 9, kClientOutputStep, Clock::now()).ok());
  EXPECT_EQ(box.abort_entries(), 1u);
  box.DropSender(1);  // a violation: everything goes
  EXPECT_EQ(box.parked(), 0u);
  EXPECT_EQ(box.abort_entries(), 0u);
}

TEST(Mailbox, EndedSessionDropsLateFrames) {
  Mailbox box(2);
  ASSERT_TRUE(box.Deliver(Data(1, 1, 1, Bytes{1})).ok());
  box.EndSession(1);
  EXPECT_EQ(box.parked(), 0u);
  ASSERT_TRUE(box.Deliver(Data(1, 2, 1, Bytes{1})).ok());
  EXPECT_EQ(box.parked(), 0u);
}

TEST(Wire, AbortRoundTripsWithItsReporterAndRejectsMalformed) {
  auto ab = DecodeAbort(EncodeAbort(AbortInfo{0, 77, 3, StatusCode::kDataLoss, 1}), 5, 4);
  ASSERT_TRUE(ab.ok());
  EXPECT_EQ(*ab, (AbortInfo{5, 77, 3, StatusCode::kDataLoss, 1}));
  EXPECT_TRUE(DecodeAbort(EncodeAbort(AbortInfo{0, 1, -1, StatusCode::kDataLoss, 0}), 5, 4).ok());
  EXPECT_FALSE(DecodeAbort(Bytes{1, 2, 3}, 0, 4).ok());
  EXPECT_FALSE(DecodeAbort(EncodeAbort(AbortInfo{0, 77, 4, StatusCode::kDataLoss, 1}), 5, 4).ok());
  EXPECT_FALSE(DecodeAbort(EncodeAbort(AbortInfo{0, 77, 3, StatusCode::kDataLoss, -1}), 5, 4).ok());
  Bytes v1 = EncodeAbort(AbortInfo{0, 77, 3, StatusCode::kDataLoss, 1});
  v1[0] = 1;
  EXPECT_FALSE(DecodeAbort(v1, 5, 4).ok());
  Bytes cause = EncodeAbort(AbortInfo{0, 77, 3, StatusCode::kDataLoss, 1});
  cause[13] = 200;
  EXPECT_FALSE(DecodeAbort(cause, 5, 4).ok());
}

}  // namespace
}  // namespace privauction
