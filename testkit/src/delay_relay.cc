#include "privauction/testkit/delay_relay.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>

namespace privauction::testkit {
namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using boost::system::error_code;
using privauction::Result;
using privauction::Status;

constexpr size_t kReadBufferBytes = 64 * 1024;
constexpr size_t kMinPacedReadBytes = 512;
constexpr size_t kMaxQueuedBytes = 8 * 1024 * 1024;
constexpr auto kAcceptRetryDelay = std::chrono::milliseconds(10);

bool ValidOptions(const RelayOptions& options) {
  return options.one_way_delay.count() >= 0 && options.jitter.count() >= 0 &&
         options.corrupt_probability >= 0 && options.corrupt_probability <= 1;
}

RelayOptions Clamped(RelayOptions options) {
  using std::chrono::microseconds;
  options.one_way_delay = std::max(options.one_way_delay, microseconds(0));
  options.jitter = std::max(options.jitter, microseconds(0));
  // Written so that NaN becomes 0.
  options.corrupt_probability =
      options.corrupt_probability > 0 ? std::min(options.corrupt_probability, 1.0) : 0.0;
  return options;
}

// What to do with one chunk just read, drawn under the options lock.
struct ChunkPlan {
  Clock::duration delay{0};  // one-way delay plus the jitter sample
  uint64_t rate = 0;         // bytes per second; 0: unlimited
  std::optional<size_t> flip_bit;
};

struct Chunk {
  std::vector<uint8_t> data;
  Clock::time_point release;
};

class Pair;

}  // namespace

class DelayRelay::Impl {
 public:
  Impl(const tcp::endpoint& target, const RelayOptions& options)
      : acceptor_(io_), retry_timer_(io_), target_(target), options_(options), rng_(options.seed) {}

  Status Listen();
  void Accept();  // relay thread only
  void Cut();
  void SetOptions(const RelayOptions& options);
  void Stop();
  ChunkPlan PlanChunk(size_t size);
  size_t ReadSize();

  asio::io_context io_;
  tcp::acceptor acceptor_;
  asio::steady_timer retry_timer_;
  const tcp::endpoint target_;
  uint16_t port_ = 0;
  std::thread thread_;

  // Relay thread only.
  std::vector<std::weak_ptr<Pair>> pairs_;
  bool stopping_ = false;

  std::mutex options_mu_;  // guards options_ and rng_
  RelayOptions options_;
  std::mt19937_64 rng_;

  std::atomic<uint64_t> connections_{0};
  std::atomic<uint64_t> bytes_forwarded_{0};
  std::atomic<uint64_t> chunks_corrupted_{0};

  std::mutex stop_mu_;  // held for the whole of Stop()
  bool stopped_ = false;
};

namespace {

// One accepted client connection and its connection to the target. Direction d reads from
// sockets_[d] and writes to sockets_[1 - d] (0: client, 1: target). Relay thread only; kept
// alive by the shared_ptr that every pending handler captures.
class Pair : public std::enable_shared_from_this<Pair> {
 public:
  Pair(DelayRelay::Impl* relay, tcp::socket client)
      : relay_(relay),
        sockets_{std::move(client), tcp::socket(relay->io_)},
        dirs_{Direction(relay->io_), Direction(relay->io_)} {}

  void Start();
  // Closes both sockets; `reset` makes them send RST instead of FIN. Queued bytes are dropped.
  void Close(bool reset);

 private:
  struct Direction {
    explicit Direction(asio::io_context& io) : timer(io), buffer(kReadBufferBytes) {}
    asio::steady_timer timer;  // waits for the head chunk's release time
    std::vector<uint8_t> buffer;
    std::deque<Chunk> queue;
    size_t queued_bytes = 0;
    Clock::time_point link_free{};     // when pacing lets the next chunk start
    Clock::time_point last_release{};  // release time of the last chunk queued
    bool reading = false;
    bool writing = false;  // an async_write or a timer wait is in flight
    bool eof = false;      // the read side is done (EOF or error)
    bool failed = false;   // ... by an error other than EOF
    bool shut = false;     // the write side was shut down after the flush
  };

  void Read(int d);
  void OnRead(int d, const error_code& ec, size_t size);
  void Flush(int d);
  void OnWritten(int d, const error_code& ec, size_t size);

  DelayRelay::Impl* const relay_;
  std::array<tcp::socket, 2> sockets_;
  std::array<Direction, 2> dirs_;
  bool closed_ = false;
};

void Pair::Start() {
  sockets_[1].async_connect(relay_->target_, [self = shared_from_this()](const error_code& ec) {
    if (self->closed_) return;
    if (ec) {
      self->Close(/*reset=*/true);
      return;
    }
    error_code ignored;
    for (tcp::socket& socket : self->sockets_) socket.set_option(tcp::no_delay(true), ignored);
    self->Read(0);
    self->Read(1);
  });
}

void Pair::Close(bool reset) {
  if (closed_) return;
  closed_ = true;
  for (tcp::socket& socket : sockets_) {
    error_code ignored;
    if (reset && socket.is_open()) socket.set_option(asio::socket_base::linger(true, 0), ignored);
    socket.close(ignored);
  }
  // The queues stay until the pair is destroyed: an aborted write may still refer to its chunk.
  for (Direction& dir : dirs_) dir.timer.cancel();
}

void Pair::Read(int d) {
  Direction& dir = dirs_[d];
  if (closed_ || dir.reading || dir.eof || dir.queued_bytes > kMaxQueuedBytes) return;
  dir.reading = true;
  const size_t size = std::min(relay_->ReadSize(), dir.buffer.size());
  sockets_[d].async_read_some(
      asio::buffer(dir.buffer.data(), size),
      [self = shared_from_this(), d](const error_code& ec, size_t n) { self->OnRead(d, ec, n); });
}

void Pair::OnRead(int d, const error_code& ec, size_t size) {
  Direction& dir = dirs_[d];
  dir.reading = false;
  if (closed_) return;
  if (size > 0) {
    const ChunkPlan plan = relay_->PlanChunk(size);
    Chunk chunk{std::vector<uint8_t>(dir.buffer.begin(), dir.buffer.begin() + size), {}};
    if (plan.flip_bit) chunk.data[*plan.flip_bit / 8] ^= uint8_t(1u << (*plan.flip_bit % 8));
    Clock::time_point sent = std::max(Clock::now(), dir.link_free);
    if (plan.rate > 0) sent += std::chrono::nanoseconds(uint64_t{size} * 1'000'000'000 / plan.rate);
    dir.link_free = sent;
    chunk.release = std::max(sent + plan.delay, dir.last_release);
    dir.last_release = chunk.release;
    dir.queued_bytes += size;
    dir.queue.push_back(std::move(chunk));
  }
  if (ec) {
    dir.eof = true;
    dir.failed = ec != asio::error::eof;
  }
  Flush(d);
  Read(d);
}

void Pair::Flush(int d) {
  Direction& dir = dirs_[d];
  if (closed_ || dir.writing) return;
  if (dir.queue.empty()) {
    if (!dir.eof || dir.shut) return;
    if (dir.failed) {  // the reading side is gone: nothing more can cross in either direction
      Close(/*reset=*/true);
      return;
    }
    dir.shut = true;
    error_code ignored;
    sockets_[1 - d].shutdown(tcp::socket::shutdown_send, ignored);
    if (dirs_[1 - d].shut) Close(/*reset=*/false);
    return;
  }
  dir.writing = true;
  auto self = shared_from_this();
  const Chunk& head = dir.queue.front();
  if (Clock::now() < head.release) {
    dir.timer.expires_at(head.release);
    dir.timer.async_wait([self, d](const error_code&) {
      self->dirs_[d].writing = false;
      self->Flush(d);
    });
    return;
  }
  asio::async_write(sockets_[1 - d], asio::buffer(head.data),
                    [self, d](const error_code& ec, size_t n) { self->OnWritten(d, ec, n); });
}

void Pair::OnWritten(int d, const error_code& ec, size_t size) {
  Direction& dir = dirs_[d];
  dir.writing = false;
  if (closed_) return;
  if (ec) {
    Close(/*reset=*/true);
    return;
  }
  relay_->bytes_forwarded_.fetch_add(size, std::memory_order_relaxed);
  dir.queued_bytes -= dir.queue.front().data.size();
  dir.queue.pop_front();
  Flush(d);
  Read(d);  // resumes reading if backpressure had stopped it
}

}  // namespace

Status DelayRelay::Impl::Listen() {
  const tcp::endpoint local(asio::ip::address_v4::loopback(), 0);
  error_code ec;
  acceptor_.open(local.protocol(), ec);
  if (!ec) acceptor_.bind(local, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (!ec) port_ = acceptor_.local_endpoint(ec).port();
  if (ec) return Status::Unavailable("delay relay: cannot listen on 127.0.0.1: " + ec.message());
  Accept();
  return Status::Ok();
}

void DelayRelay::Impl::Accept() {
  acceptor_.async_accept([this](const error_code& ec, tcp::socket socket) {
    if (stopping_ || ec == asio::error::operation_aborted) return;
    if (ec) {  // e.g. out of descriptors: retry a little later instead of spinning
      retry_timer_.expires_after(kAcceptRetryDelay);
      retry_timer_.async_wait([this](const error_code& wait_ec) {
        if (!wait_ec && !stopping_) Accept();
      });
      return;
    }
    connections_.fetch_add(1, std::memory_order_relaxed);
    auto pair = std::make_shared<Pair>(this, std::move(socket));
    std::erase_if(pairs_, [](const std::weak_ptr<Pair>& p) { return p.expired(); });
    pairs_.push_back(pair);
    pair->Start();
    Accept();
  });
}

void DelayRelay::Impl::Cut() {
  asio::post(io_, [this] {
    for (const std::weak_ptr<Pair>& weak : pairs_) {
      if (std::shared_ptr<Pair> pair = weak.lock()) pair->Close(/*reset=*/true);
    }
    pairs_.clear();
  });
}

void DelayRelay::Impl::SetOptions(const RelayOptions& options) {
  std::lock_guard<std::mutex> lock(options_mu_);
  if (options.seed != options_.seed) rng_.seed(options.seed);
  options_ = Clamped(options);
}

void DelayRelay::Impl::Stop() {
  std::lock_guard<std::mutex> lock(stop_mu_);
  if (stopped_) return;
  stopped_ = true;
  asio::post(io_, [this] {
    stopping_ = true;
    error_code ignored;
    acceptor_.close(ignored);
    retry_timer_.cancel();
    for (const std::weak_ptr<Pair>& weak : pairs_) {
      if (std::shared_ptr<Pair> pair = weak.lock()) pair->Close(/*reset=*/false);
    }
    pairs_.clear();
    // Handlers still queued are destroyed with io_, releasing the last pairs.
    io_.stop();
  });
  if (thread_.joinable()) thread_.join();
}

ChunkPlan DelayRelay::Impl::PlanChunk(size_t size) {
  std::lock_guard<std::mutex> lock(options_mu_);
  ChunkPlan plan;
  plan.rate = options_.rate_bytes_per_second;
  int64_t jitter_us = 0;
  if (options_.jitter.count() > 0) {
    jitter_us = std::uniform_int_distribution<int64_t>(0, options_.jitter.count())(rng_);
  }
  plan.delay = options_.one_way_delay + std::chrono::microseconds(jitter_us);
  if (options_.corrupt_probability > 0 &&
      std::bernoulli_distribution(options_.corrupt_probability)(rng_)) {
    plan.flip_bit = std::uniform_int_distribution<size_t>(0, size * 8 - 1)(rng_);
    chunks_corrupted_.fetch_add(1, std::memory_order_relaxed);
  }
  return plan;
}

// Under pacing, reads are kept to about 10 ms of the rate so that a slow link trickles bytes
// instead of releasing 64 KiB at once.
size_t DelayRelay::Impl::ReadSize() {
  std::lock_guard<std::mutex> lock(options_mu_);
  const uint64_t rate = options_.rate_bytes_per_second;
  if (rate == 0) return kReadBufferBytes;
  return static_cast<size_t>(
      std::clamp<uint64_t>(rate / 100, kMinPacedReadBytes, kReadBufferBytes));
}

DelayRelay::DelayRelay(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

DelayRelay::~DelayRelay() { Stop(); }

Result<std::unique_ptr<DelayRelay>> DelayRelay::Start(const tcp::endpoint& target,
                                                      const RelayOptions& options) {
  if (!ValidOptions(options)) {
    return Status::InvalidArgument(
        "delay relay: delays must be >= 0 and corrupt_probability in [0, 1]");
  }
  try {
    auto impl = std::make_unique<Impl>(target, options);
    PA_RETURN_IF_ERROR(impl->Listen());
    std::unique_ptr<DelayRelay> relay(new DelayRelay(std::move(impl)));
    Impl* raw = relay->impl_.get();
    raw->thread_ = std::thread([raw] { raw->io_.run(); });
    return relay;
  } catch (const std::exception& e) {  // thread creation, io_context set-up, allocation
    return Status::Internal(std::string("delay relay: cannot start: ") + e.what());
  }
}

uint16_t DelayRelay::port() const { return impl_->port_; }

void DelayRelay::Cut() { impl_->Cut(); }

void DelayRelay::SetOptions(const RelayOptions& options) { impl_->SetOptions(options); }

RelayStats DelayRelay::stats() const {
  RelayStats stats;
  stats.connections = impl_->connections_.load(std::memory_order_relaxed);
  stats.bytes_forwarded = impl_->bytes_forwarded_.load(std::memory_order_relaxed);
  stats.chunks_corrupted = impl_->chunks_corrupted_.load(std::memory_order_relaxed);
  return stats;
}

void DelayRelay::Stop() { impl_->Stop(); }

}  // namespace privauction::testkit
