// Notifier: the daemon's side of systemd's notification protocol (sd_notify(3)) for a
// Type=notify unit: READY=1, STATUS=, STOPPING=1, RELOADING=1, ERRNO= and watchdog pings.
//
// Without NOTIFY_SOCKET (not started by systemd) every call does nothing and returns false.
// Watchdog: when the unit sets WatchdogSec= (sd_watchdog_enabled), StartWatchdog pings
// WATCHDOG=1 from a steady_timer on the io_context at half the interval, so a wedged io
// loop stops the pings and systemd restarts the daemon.
//
// Threading: every method may be called from any thread; the pings run on the io_context.
// Errors: nothing throws; a failed send is logged at debug level (systemd may be gone).
// Status texts are public (peer ids, auction ids, counts): never a value or an assignment.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include <boost/asio/io_context.hpp>
#include <spdlog/logger.h>

#include "privauctiond/api_types.h"

namespace privauctiond {

// A one-line STATUS= text for `status`: links, then the running auction or the first waiting one
// with the robots it waits for, e.g. "3/4 peers linked; auction a17: waiting for robot-03".
// Public data only (ids and counts).
std::string SystemdStatusLine(const ServiceStatus& status);

class Notifier {
 public:
  Notifier(boost::asio::io_context& io, std::shared_ptr<spdlog::logger> log);
  ~Notifier();  // StopWatchdog()
  Notifier(const Notifier&) = delete;
  Notifier& operator=(const Notifier&) = delete;

  // Each returns true if a notification was sent (false: no NOTIFY_SOCKET, or it failed).
  bool Ready();                       // READY=1 (also after a reload)
  bool Status(std::string_view text);  // STATUS=text; a text equal to the last one is not resent
  bool Stopping();                    // STOPPING=1
  bool Reloading();                   // RELOADING=1 (then Ready() when the reload is done)
  bool Fatal(std::string_view text, int error);  // STATUS=text and ERRNO=error, before exiting

  // The watchdog interval systemd asks for, if any.
  static std::optional<std::chrono::microseconds> WatchdogInterval();
  // Starts the pings (one at once, then every interval/2); false when no watchdog is enabled.
  bool StartWatchdog();
  void StopWatchdog();

 private:
  bool Send(const std::string& state);
  struct Pinger;

  boost::asio::io_context& io_;
  std::shared_ptr<spdlog::logger> log_;
  std::shared_ptr<Pinger> pinger_;  // guarded by mu_
  std::mutex mu_;
  std::string last_status_;  // mu_
};

}  // namespace privauctiond
