#include "privauction/link_model.h"

#include <cmath>

namespace privauction {

Status CheckLinkModel(const LinkModel& link) {
  if (!std::isfinite(link.rtt_ms) || link.rtt_ms < 0 || link.rtt_ms > 10000) {
    return Status::InvalidArgument("link RTT must be 0..10000 ms");
  }
  if (!std::isfinite(link.mbit) || link.mbit <= 0 || link.mbit > 1e6) {
    return Status::InvalidArgument("link bandwidth must be more than 0 and at most 1000000 Mbit/s");
  }
  return Status::Ok();
}

double ModelledSeconds(const LinkModel& link, uint64_t rounds, uint64_t bytes_total) {
  const double latency_s = static_cast<double>(rounds) * link.rtt_ms / 2.0 / 1000.0;
  const double airtime_s = static_cast<double>(bytes_total) * 8.0 / (link.mbit * 1e6);
  return latency_s + airtime_s;
}

}  // namespace privauction
