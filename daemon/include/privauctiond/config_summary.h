// Public summaries of a configuration for the daemon's log lines: the fleet at start-up, and
// what a SIGHUP reload could not apply. Pure functions; configurations hold nothing secret.
#pragma once

#include <string>

#include "privauctiond/config.h"

namespace privauctiond {

// "robot-01 (robot), robot-02 (robot), helper-01 (helper)": the whole fleet, this peer first.
std::string FleetList(const DaemonConfig& config);

// The sections of `next` that differ from `current` and that only a restart applies
// ("[peer], [auction]"); empty when only the log level and the [timeouts] a reload applies
// (submit_s, receive_ms, progress_ms, setup_ms) changed. Every key of [peer], [[peers]],
// [tls], [api], [auction] and [results] counts, and of [timeouts] the link timings the mesh
// took at start (dead_after_ms, heartbeat_ms, handshake_ms).
std::string RestartOnlyChanges(const DaemonConfig& current, const DaemonConfig& next);

// For the start-up journal: why malicious mode costs this fleet more than twice the bytes, and
// what is cheaper, when it has more computing peers (all peers, or the committee) than PRSS
// serves (12); empty otherwise.
std::string SecurityCostNote(const DaemonConfig& config);

}  // namespace privauctiond
