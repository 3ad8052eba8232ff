// LinkModel: what an auction's traffic costs on the fleet's radio channel.
//
// Robots share one channel (Wi-Fi), so what bounds an auction there is the bytes all parties
// send, not only the rounds. In a round every party sends at once and then waits for the
// others, so a round costs one one-way delay (RTT / 2); the bytes of all parties share the one
// channel of `mbit` Mbit/s:
//
//   modelled_s = rounds * rtt_ms / 2 / 1000 + bytes_total * 8 / (mbit * 10^6)
//
// where `rounds` is the session's round count (the same on every party) and `bytes_total` the
// payload bytes sent by all parties together. Framing and TLS overhead are not counted (a few
// per cent at the frame sizes of an auction). Defaults: a Wi-Fi channel, 4 ms RTT and
// 50 Mbit/s; a wired LAN is about 0.5 ms and 1000 Mbit/s. See doc/protocols.md, "Traffic".
#pragma once

#include <cstdint>

#include "privauction/status.h"

namespace privauction {

struct LinkModel {
  double rtt_ms = 4.0;
  double mbit = 50.0;
};

// InvalidArgument unless 0 <= rtt_ms <= 10000 and 0 < mbit <= 10^6 (finite).
Status CheckLinkModel(const LinkModel& link);

// The formula above, in seconds. `link` must pass CheckLinkModel.
double ModelledSeconds(const LinkModel& link, uint64_t rounds, uint64_t bytes_total);

}  // namespace privauction
