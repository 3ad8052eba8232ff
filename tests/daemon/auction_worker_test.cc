// The fleet service's worker alone (auction_worker.h): jobs run one at a time in start order,
// Take hands back only queued jobs with their rows, Queued shows no row, Stop drops the queue
// and waits for the running job, and a job pushed after Stop never runs. No mesh, no MPC.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "privauctiond/auction_worker.h"

namespace privauctiond {
namespace {

using namespace std::chrono_literals;

AuctionJob Job(const std::string& id, uint64_t session, std::vector<int64_t> row = {1, 2, 3}) {
  AuctionJob job;
  job.auction = id;
  job.session = session;
  job.tasks = static_cast<int>(row.size());
  job.value_bits = 8;
  job.row = std::move(row);
  job.attempt = 1;
  job.participants = 0b1011;
  return job;
}

// What the worker ran, and a gate that holds `run` until opened.
struct Recorder {
  std::mutex mu;
  std::condition_variable cv;
  std::vector<std::string> ran;
  std::vector<std::vector<int64_t>> rows;
  int inside = 0, most_inside = 0;
  bool open = false;

  AuctionWorker::Run Run() {
    return [this](AuctionJob& job) {
      std::unique_lock<std::mutex> lock(mu);
      most_inside = std::max(most_inside, ++inside);
      ran.push_back(job.auction);
      rows.push_back(job.row);
      cv.notify_all();
      // Bounded: a test that forgets to open the gate fails instead of hanging.
      cv.wait_for(lock, 20s, [&] { return open; });
      --inside;
    };
  }
  void Open() {
    std::lock_guard<std::mutex> lock(mu);
    open = true;
    cv.notify_all();
  }
  bool WaitRan(size_t n) {
    std::unique_lock<std::mutex> lock(mu);
    return cv.wait_for(lock, 20s, [&] { return ran.size() >= n; });
  }
  std::vector<std::string> Ran() {
    std::lock_guard<std::mutex> lock(mu);
    return ran;
  }
};

TEST(AuctionWorker, RunsJobsOneAtATimeInTheOrderTheyWereStarted) {
  Recorder rec;
  AuctionWorker worker(rec.Run());
  worker.Push(Job("a", 1));
  ASSERT_TRUE(rec.WaitRan(1));  // "a" is in run, held at the gate
  worker.Push(Job("b", 2));
  worker.Push(Job("c", 3));
  EXPECT_EQ(worker.queued(), 2u);
  rec.Open();
  ASSERT_TRUE(rec.WaitRan(3));
  worker.Stop();
  EXPECT_EQ(rec.Ran(), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(rec.most_inside, 1);
  EXPECT_EQ(rec.rows[1], (std::vector<int64_t>{1, 2, 3}));  // run sees the job's row
}

TEST(AuctionWorker, TakeHandsBackOnlyQueuedJobsThatMatchWithTheirRows) {
  Recorder rec;
  AuctionWorker worker(rec.Run());
  worker.Push(Job("running", 7));
  ASSERT_TRUE(rec.WaitRan(1));
  worker.Push(Job("declined", 7, {4, 5}));
  worker.Push(Job("other", 8));
  std::vector<AuctionJob> taken =
      worker.Take([](const AuctionJob& j) { return j.session == 7; });
  ASSERT_EQ(taken.size(), 1u);  // not the one run already has
  EXPECT_EQ(taken[0].auction, "declined");
  EXPECT_EQ(taken[0].row, (std::vector<int64_t>{4, 5}));
  EXPECT_EQ(taken[0].participants, 0b1011u);
  EXPECT_EQ(worker.queued(), 1u);
  rec.Open();
  ASSERT_TRUE(rec.WaitRan(2));
  worker.Stop();
  EXPECT_EQ(rec.Ran(), (std::vector<std::string>{"running", "other"}));
}

TEST(AuctionWorker, QueuedShowsEveryFieldButTheRow) {
  Recorder rec;
  AuctionWorker worker(rec.Run());
  worker.Push(Job("first", 1));
  ASSERT_TRUE(rec.WaitRan(1));
  worker.Push(Job("second", 2, {9, 9, 9, 9}));
  const std::vector<AuctionJob> q = worker.Queued();
  ASSERT_EQ(q.size(), 1u);
  EXPECT_EQ(q[0].auction, "second");
  EXPECT_EQ(q[0].session, 2u);
  EXPECT_EQ(q[0].tasks, 4);
  EXPECT_EQ(q[0].value_bits, 8);
  EXPECT_EQ(q[0].attempt, 1);
  EXPECT_EQ(q[0].participants, 0b1011u);
  EXPECT_TRUE(q[0].row.empty());
  EXPECT_EQ(worker.queued(), 1u);  // still queued, row and all
  rec.Open();
  ASSERT_TRUE(rec.WaitRan(2));
  EXPECT_EQ(rec.rows[1], (std::vector<int64_t>{9, 9, 9, 9}));
}

TEST(AuctionWorker, StopDropsTheQueueAndWaitsForTheRunningJob) {
  Recorder rec;
  AuctionWorker worker(rec.Run());
  worker.Push(Job("running", 1));
  ASSERT_TRUE(rec.WaitRan(1));
  worker.Push(Job("queued", 2));
  std::thread opener([&] {
    std::this_thread::sleep_for(100ms);
    rec.Open();
  });
  worker.Stop();  // returns only once "running" left run
  {
    std::lock_guard<std::mutex> lock(rec.mu);
    EXPECT_EQ(rec.inside, 0);
    EXPECT_TRUE(rec.open);
  }
  opener.join();
  EXPECT_EQ(rec.Ran(), (std::vector<std::string>{"running"}));
  EXPECT_EQ(worker.queued(), 0u);
}

TEST(AuctionWorker, AJobPushedAfterStopNeverRuns) {
  Recorder rec;
  rec.Open();
  AuctionWorker worker(rec.Run());
  worker.Stop();
  worker.Push(Job("late", 1));
  EXPECT_EQ(worker.queued(), 0u);
  worker.Stop();  // twice is fine
  EXPECT_TRUE(rec.Ran().empty());
}

TEST(AuctionWorker, ClearDropsQueuedJobsAndSaysHowMany) {
  Recorder rec;
  AuctionWorker worker(rec.Run());
  worker.Push(Job("running", 1));
  ASSERT_TRUE(rec.WaitRan(1));
  worker.Push(Job("x", 2));
  worker.Push(Job("y", 3));
  EXPECT_EQ(worker.Clear(), 2u);
  EXPECT_EQ(worker.queued(), 0u);
  rec.Open();
  worker.Stop();
  EXPECT_EQ(rec.Ran(), (std::vector<std::string>{"running"}));
}

}  // namespace
}  // namespace privauctiond
