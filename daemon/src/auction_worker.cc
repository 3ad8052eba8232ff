// The fleet service's worker thread and its queue (auction_worker.h).
#include "privauctiond/auction_worker.h"

#include <utility>

#include "privauction/random.h"

namespace privauctiond {

namespace {

void Wipe(AuctionJob& job) {
  privauction::SecureWipe(job.row);
  job.row.clear();
  job.row.shrink_to_fit();
}

}  // namespace

AuctionWorker::AuctionWorker(Run run) : run_(std::move(run)), thread_([this] { Loop(); }) {}

AuctionWorker::~AuctionWorker() { Stop(); }

void AuctionWorker::Push(AuctionJob job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!stop_) {
      jobs_.push_back(std::move(job));
      cv_.notify_one();
      return;
    }
  }
  Wipe(job);
}

std::vector<AuctionJob> AuctionWorker::Take(const std::function<bool(const AuctionJob&)>& match) {
  std::vector<AuctionJob> taken;
  std::lock_guard<std::mutex> lock(mu_);
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    if (match(*it)) {
      taken.push_back(std::move(*it));
      it = jobs_.erase(it);
    } else {
      ++it;
    }
  }
  return taken;
}

size_t AuctionWorker::Clear() {
  std::deque<AuctionJob> dropped;
  {
    std::lock_guard<std::mutex> lock(mu_);
    dropped.swap(jobs_);
  }
  for (auto& job : dropped) Wipe(job);
  return dropped.size();
}

std::vector<AuctionJob> AuctionWorker::Queued() const {
  std::vector<AuctionJob> out;
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& job : jobs_) {
    AuctionJob copy;  // every field but the row, which stays here
    copy.auction = job.auction;
    copy.session = job.session;
    copy.tasks = job.tasks;
    copy.value_bits = job.value_bits;
    copy.task_hash = job.task_hash;
    copy.attempt = job.attempt;
    copy.participants = job.participants;
    out.push_back(std::move(copy));
  }
  return out;
}

size_t AuctionWorker::queued() const {
  std::lock_guard<std::mutex> lock(mu_);
  return jobs_.size();
}

void AuctionWorker::Stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  Clear();
  if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
}

void AuctionWorker::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    cv_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
    if (stop_) return;
    AuctionJob job = std::move(jobs_.front());
    jobs_.pop_front();
    lock.unlock();
    run_(job);
    Wipe(job);
    lock.lock();
  }
}

}  // namespace privauctiond
