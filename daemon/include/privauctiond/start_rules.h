// Whether a daemon runs an auction the coordinator started (doc/daemon.md, "Readiness"): the
// rule alone, on public metadata, so that it is tested without a fleet. The service gathers
// what it knows of the auction into a StartView and declines the start with the reason.
#pragma once

#include <string>

#include "privauctiond/control_message.h"

namespace privauctiond {

// What this daemon holds of the auction a start names.
struct StartView {
  bool ended = false;    // it has a final result here, or its id is remembered as ended
  bool live = false;     // a live submission (robot) or a start it already took (helper)
  bool waiting = false;  // live and not yet starting or running
  int tasks = 0;         // live: its task list and value range
  std::string task_hash;
  int value_bits = 0;
};

// Why this daemon must decline `start`, or "" to run it. `robot`: this daemon is a robot (a
// helper takes any start it has not seen, within its ceiling); `stopping`: it is shutting down;
// `link_down`: a peer whose link is down ("" if every link is up: set-up could not reach it);
// `ceiling`: the fleet's [auction] value_bits.
std::string StartRefusal(const StartMessage& start, const StartView& here, bool robot,
                         bool stopping, const std::string& link_down, int ceiling);

}  // namespace privauctiond
