// RefusalLog: the bookkeeping behind the mesh's refused-connection warnings, so that a flood of
// refused connections (accepted, never authenticated) cannot flood the journal
// (MeshOptions::refusal_log_interval, doc/threat-model.md "Links", doc/wire-format.md).
//
// Rule: the first refusal from a source address opens an interval and is logged
//   connection from ADDR:PORT refused: REASON
// the others from that address within the interval are only counted, and when the interval ends
// one line gives their number (nothing if there were none):
//   connection from ADDR: N more refused in the last 60 s (last: REASON)
// At most `max_addresses` addresses are tracked. While every tracked address is inside its
// interval, the refusals from any other address are counted all together, in an interval of
// their own that the first of them opens:
//   connections from more than K addresses at once: N refused from the others in the last 60 s
//   (last: from ADDR:PORT: REASON)
// An interval of 0 logs every refusal.
//
// Time: the class reads no clock. The caller passes `now` (the mesh: steady_clock::now()) and
// arms its own timer for NextDeadline(); an interval found over in Refused() (a late timer) is
// ended there. Threat model: a source address is whatever the peer's TCP connection came from;
// the bound on tracked addresses caps memory and lines per interval whatever the addresses.
//
// Threading: not thread-safe. PeerMesh uses it on its mesh strand only. Nothing throws but
// std::bad_alloc.
#pragma once

#include <spdlog/logger.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

namespace privauctiond::net {

class RefusalLog {
 public:
  using Clock = std::chrono::steady_clock;

  // `interval`: how long one address's first logged refusal covers the next ones.
  // `max_addresses`: addresses tracked at once (values below 1 count as 1). `log`: where the
  // lines go, all at warn level; must not be null. The log is shared, not owned.
  RefusalLog(std::chrono::milliseconds interval, int max_addresses,
             std::shared_ptr<spdlog::logger> log);

  // A refused connection at `now`: `source` is its IP address (the key of the table), `remote`
  // its address and port (as printed), `reason` why it was refused. Logs the refusal or counts
  // it; may first end intervals that are over by `now`, logging their counts.
  void Refused(const std::string& source, const std::string& remote, const std::string& reason,
               Clock::time_point now);

  // Ends every interval that is over by `now` (`all`: every open one, as on Stop), logging the
  // counts of those that counted any. An address whose interval ended is logged again on its
  // next refusal.
  void EndIntervals(Clock::time_point now, bool all);

  // When the earliest open interval ends (its start plus the interval); nullopt when none is
  // open. The caller ends it with EndIntervals(now, false) at or after that time.
  std::optional<Clock::time_point> NextDeadline() const;

 private:
  // The refusals of one interval: the one that opened it was logged, `more` were not.
  struct Tally {
    Clock::time_point since;  // when the interval began
    uint64_t more = 0;
    std::string last;  // what the last of `more` said
  };

  void EndInterval(const std::string& source, const Tally& t) const;
  void EndUntrackedInterval();

  const std::chrono::milliseconds interval_;
  const size_t capacity_;  // at least 1
  const std::shared_ptr<spdlog::logger> log_;
  // Open intervals by source address (at most capacity_), and the one of every other address
  // while those are all open (open iff untracked_.more > 0).
  std::map<std::string, Tally> refusals_;
  Tally untracked_;
};

}  // namespace privauctiond::net
