#include "privauction/abort_agreement.h"

#include <algorithm>
#include <chrono>
#include <thread>
#include <tuple>

#include "privauction/wire.h"

namespace privauction {

bool AbortBefore(const AbortInfo& a, const AbortInfo& b) {
  return std::make_tuple(a.step, a.culprit, static_cast<int>(a.cause), a.reporter) <
         std::make_tuple(b.step, b.culprit, static_cast<int>(b.cause), b.reporter);
}

// A party that has heard from every peer stops collecting at once; one that has not (some link
// is down) collects until the grace period ends.
AbortInfo AgreeAbort(Transport& transport, const AbortInfo& mine, const std::vector<int>& peers,
                     Clock::duration grace) {
  transport.SendAbort(mine.session, EncodeAbort(mine));
  AbortInfo agreed = mine, announced = mine;
  const auto until = Clock::now() + grace;
  while (true) {
    std::vector<bool> heard(peers.size(), false);
    for (const auto& [sender, payload] : transport.CollectAborts(mine.session, until)) {
      Result<AbortInfo> other = DecodeAbort(payload, mine.session, transport.parties());
      const AbortInfo o = other.ok() ? *other
                                     : AbortInfo{mine.session, mine.step, sender,
                                                 StatusCode::kDataLoss, transport.self()};
      if (AbortBefore(o, agreed)) agreed = o;
      const auto it = std::find(peers.begin(), peers.end(), sender);
      if (it != peers.end()) heard[it - peers.begin()] = true;
    }
    if (AbortBefore(agreed, announced)) {
      transport.SendAbort(mine.session, EncodeAbort(agreed));
      announced = agreed;
    }
    const bool everyone = std::all_of(heard.begin(), heard.end(), [](bool h) { return h; });
    if (everyone || Clock::now() >= until) break;
    std::this_thread::sleep_for(
        std::min<Clock::duration>(std::chrono::milliseconds(5), until - Clock::now()));
  }
  return agreed;
}

}  // namespace privauction
