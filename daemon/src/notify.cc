// systemd notification (notify.h).
#include "privauctiond/notify.h"

#include <atomic>
#include <cerrno>
#include <cstring>

#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <systemd/sd-daemon.h>

namespace privauctiond {

namespace asio = boost::asio;
using boost::system::error_code;

namespace {

bool Notify(spdlog::logger& log, const std::string& state) {
  const int rc = sd_notify(/*unset_environment=*/0, state.c_str());
  if (rc < 0) log.debug("sd_notify failed: {}", std::strerror(-rc));
  return rc > 0;
}

}  // namespace

// The watchdog's timer; kept alive by its own pending wait, stopped by a flag.
struct Notifier::Pinger : std::enable_shared_from_this<Pinger> {
  Pinger(asio::io_context& io, std::chrono::microseconds period,
         std::shared_ptr<spdlog::logger> log)
      : strand(asio::make_strand(io)), timer(strand), period(period), log(std::move(log)) {}

  void Ping() {  // on strand
    if (stopped) return;
    Notify(*log, "WATCHDOG=1");
    timer.expires_after(period);
    timer.async_wait([self = shared_from_this()](const error_code& ec) {
      if (!ec) self->Ping();
    });
  }
  void Stop() {
    stopped = true;
    asio::post(strand, [self = shared_from_this()] { self->timer.cancel(); });
  }

  asio::strand<asio::io_context::executor_type> strand;
  asio::steady_timer timer;  // strand
  std::chrono::microseconds period;
  std::shared_ptr<spdlog::logger> log;
  std::atomic<bool> stopped{false};
};

std::string SystemdStatusLine(const ServiceStatus& s) {
  size_t up = 0;
  for (const PeerStatus& p : s.peers) up += p.link_up ? 1 : 0;
  std::string line = std::to_string(up) + "/" + std::to_string(s.peers.size()) + " peers linked";
  if (s.running) {
    line += "; auction " + s.running->id + " running";
  } else if (!s.queued.empty()) {
    line += "; auction " + s.queued.front().id + " starting";
  } else if (!s.waiting.empty()) {
    const AuctionSummary& w = s.waiting.front();
    line += "; auction " + w.id + ": waiting for ";
    for (size_t i = 0; i < w.not_ready.size(); ++i) line += (i ? ", " : "") + w.not_ready[i];
  } else {
    line += "; idle";
  }
  const size_t others = s.queued.size() + s.waiting.size();
  const size_t shown = !s.running && others > 0 ? 1 : 0;  // named above
  if (const size_t more = others - shown; more > 0) line += " (+" + std::to_string(more) + " more)";
  return line;
}

Notifier::Notifier(asio::io_context& io, std::shared_ptr<spdlog::logger> log)
    : io_(io), log_(std::move(log)) {}

Notifier::~Notifier() { StopWatchdog(); }

bool Notifier::Send(const std::string& state) { return Notify(*log_, state); }

bool Notifier::Ready() { return Send("READY=1"); }
bool Notifier::Stopping() { return Send("STOPPING=1"); }
bool Notifier::Reloading() { return Send("RELOADING=1"); }

bool Notifier::Status(std::string_view text) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (text == last_status_) return false;
    last_status_ = text;
  }
  return Send("STATUS=" + std::string(text));
}

bool Notifier::Fatal(std::string_view text, int error) {
  return Send("STATUS=" + std::string(text) + "\nERRNO=" + std::to_string(error));
}

std::optional<std::chrono::microseconds> Notifier::WatchdogInterval() {
  uint64_t usec = 0;
  if (sd_watchdog_enabled(/*unset_environment=*/0, &usec) <= 0 || usec == 0) return std::nullopt;
  return std::chrono::microseconds(usec);
}

bool Notifier::StartWatchdog() {
  const auto interval = WatchdogInterval();
  if (!interval) return false;
  std::lock_guard<std::mutex> lock(mu_);
  if (pinger_) return true;
  pinger_ = std::make_shared<Pinger>(io_, *interval / 2, log_);
  log_->info("watchdog: pinging every {} ms", (*interval / 2).count() / 1000);
  asio::post(pinger_->strand, [p = pinger_] { p->Ping(); });
  return true;
}

void Notifier::StopWatchdog() {
  std::shared_ptr<Pinger> p;
  {
    std::lock_guard<std::mutex> lock(mu_);
    p = std::move(pinger_);
  }
  if (p) p->Stop();
}

}  // namespace privauctiond
