// ApiServer: the local API (doc/api.md) on a Unix stream socket, newline-delimited JSON,
// served on the daemon's io_context and answered by an AuctionService.
//
// Access: the socket file has the configured mode (default 0660) and group, so only the
// daemon's user and group may connect; each connection's SO_PEERCRED (pid, uid, gid) goes into
// the log line of every accepted submit (never the values) and every refusal. The ids are real
// only outside a user namespace: the shipped unit sets no PrivateUsers= for that reason (under
// it every client would be uid 65534, and the per-uid cap one cap for all).
//
// Per connection: requests are handled one at a time in arrival order and answered in that
// order. A line longer than max_request_bytes (newline included) is answered with too_large and
// the rest of it is discarded; a malformed request gets its error; the connection survives
// both. `result` with `wait` holds only its own connection (AuctionService::OnFinal plus a
// timer); a client that disconnects while held is forgotten (its OnFinal is cancelled). A
// client that only shuts down its sending side still gets every answer, then the connection
// closes. At most max_clients connections at once, and at most ApiConfig::PerUidCap() of one
// uid; one more gets a single busy line and is closed. Refusals are logged (warn) at most once
// per refusal_log_interval; the line at the end of an interval counts the ones left out.
// Line buffers are wiped after use (they may hold a robot's row).
//
// Deadlines (so that idle clients cannot hold every slot): a request line must be complete
// within line_timeout of its first byte, and a connection with no line being read and no held
// result is closed after idle_timeout without a read or an answer sent. A held result has only
// its own wait (a line begun meanwhile gets a fresh line_timeout when it ends). On expiry the
// client gets one {"ok":false,"error":{"code":"timeout",...}} line if nothing else is being
// written to it, the connection closes, and one info line names the client and the deadline.
//
// Threading: everything runs on the io_context (each connection on its own strand, the
// listener on another); any number of threads may run it. Start, Stop and the accessors may
// be called from any thread. Handlers never throw; errors become responses or log lines.
//
// Lifetime: Stop() (or the destructor) closes the listener and every connection. The service
// and the logger must outlive the io_context's last handler of this server: call Stop(), then
// let io.run() return (or stop it), then destroy the service.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>

#include <boost/asio/io_context.hpp>
#include <spdlog/logger.h>

#include "privauction/status.h"
#include "privauctiond/auction_service.h"
#include "privauctiond/config.h"

namespace privauctiond {

class ApiServer {
 public:
  // Binds config.socket: an existing socket file there that nobody answers on is removed
  // (a stale one from a crash); a live socket or any other file is an error. Before listening,
  // the file gets config.mode and, if config.group is set, that group (by name). Errors name
  // the path and what failed; on error nothing is left listening. `version` is reported by
  // `status`.
  static privauction::Result<std::unique_ptr<ApiServer>> Bind(
      boost::asio::io_context& io, AuctionService& service, const ApiConfig& config,
      std::string version, std::shared_ptr<spdlog::logger> log);

  // Adopts `fd`, a listening Unix stream socket passed by systemd (ActivatedApiSocket). The
  // server owns it from here on; config.socket, group and mode are not used (the .socket unit
  // sets them), the limits and deadlines are.
  static privauction::Result<std::unique_ptr<ApiServer>> Adopt(
      boost::asio::io_context& io, AuctionService& service, int fd, const ApiConfig& config,
      std::string version, std::shared_ptr<spdlog::logger> log);

  ~ApiServer();  // Stop()
  ApiServer(const ApiServer&) = delete;
  ApiServer& operator=(const ApiServer&) = delete;

  // Starts accepting. The socket already accepts connections (into the backlog) once Bind or
  // Adopt returns, which is what READY=1 needs.
  void Start();
  // Closes the listener and every connection (held results are dropped); removes the socket
  // file if Bind created it. Idempotent.
  void Stop();

  const std::string& path() const;  // the bound path; for an adopted socket, its address
  size_t connections() const;       // open client connections now

  class Impl;

 private:
  explicit ApiServer(std::shared_ptr<Impl> impl);
  std::shared_ptr<Impl> impl_;
};

// The API socket passed by systemd socket activation: nullopt when none was passed
// (LISTEN_FDS unset); the fd when exactly one was passed and it is a listening Unix stream
// socket; InvalidArgument otherwise. Unsets LISTEN_FDS/LISTEN_PID so children do not inherit
// them.
privauction::Result<std::optional<int>> ActivatedApiSocket();

}  // namespace privauctiond
