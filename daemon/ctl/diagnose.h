// Why privauctionctl cannot reach privauctiond, and what to do: the advice `privauctionctl
// status` adds under its "cannot connect" line (doc/api.md, "When the daemon cannot be reached").
//
// In order: a caller without permission on the socket is told to join the socket's group
// (privauction under the package); a caller that may not read the configuration (root:privauctiond
// 0750 under the package) is told to run the same command with sudo; otherwise the installed
// `privauctiond --check --config FILE` runs (as the daemon's user when the caller is root, so
// that a key only root can read shows up), and its verdict is shown: the missing files and the
// commands that provision them, or that the set-up is usable and the daemon is just not running.
// Every answer ends with where the daemon's own account is (systemctl status, journalctl -u).
//
// Secrets: --check never prints key material (CheckSetup's contract) and nothing here reads a
// key; the advice holds paths, user and group names only. Blocking, single-threaded (fork/exec
// and a bounded wait for the child); nothing throws.
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace privauctiond::ctl {

struct DiagnoseOptions {
  std::string socket;       // the API socket that could not be reached
  bool connected = false;   // it accepted, but no answer came (systemd's socket, no daemon)
  std::string config;       // the configuration to check; empty: none is known for this socket
  std::string daemon;       // the privauctiond binary to run --check with
  std::string daemon_user;  // when the caller is root, run the check as this user (empty: as root)
  std::chrono::milliseconds timeout{10000};  // for the check; then it is killed
};

// The privauctiond that `make install` (or the package) put next to this privauctionctl's
// prefix, e.g. /usr/sbin/privauctiond; $PRIVAUCTIOND_DAEMON overrides it.
std::string InstalledDaemon();

// The user the packaged unit runs the daemon as (User=privauctiond); $PRIVAUCTIOND_USER
// overrides it, and an empty value runs the check as the caller.
std::string DaemonUser();

// The advice, one line each (without a trailing newline), for stderr.
std::vector<std::string> DiagnoseUnreachable(const DiagnoseOptions& o);

}  // namespace privauctiond::ctl
