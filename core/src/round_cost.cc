#include "privauction/round_cost.h"

#include <algorithm>

namespace privauction {

RoundCost& operator+=(RoundCost& a, const RoundCost& b) {
  a.rounds += b.rounds;
  a.messages += b.messages;
  a.bytes += b.bytes;
  return a;
}

RoundCost InteractiveRandomCost(int n, int t, size_t elements, size_t integers,
                                size_t element_bytes) {
  const uint64_t N = static_cast<uint64_t>(n), T = static_cast<uint64_t>(t);
  const uint64_t w = element_bytes, peers = N - 1 - T;
  const uint64_t B = (elements + (N - T) - 1) / (N - T), I = integers;
  RoundCost c;
  c.rounds = 1;
  if (B + I > 0) {  // parties 0..t
    c.messages += (T + 1) * peers;
    c.bytes += (T + 1) * peers * (4 + w * (B + I));
  }
  if (B > 0) {  // parties t + 1..N - 1
    c.messages += (N - 1 - T) * peers;
    c.bytes += (N - 1 - T) * peers * (4 + w * B);
  }
  return c;
}

RoundCost FusedRoundCost(Relay relay, bool prss, int n, int t, const RoundShape& s,
                         size_t element_bytes) {
  const uint64_t N = static_cast<uint64_t>(n), R = 2 * static_cast<uint64_t>(t) + 1;
  const uint64_t w = element_bytes;
  RoundCost c;
  if (relay == Relay::kAllToAll) {
    c.rounds = 1;
    const uint64_t opens = s.opens + s.product_opens;
    if (opens > 0) {
      c.messages = N * (N - 1);
      c.bytes = 4 * N * (N - 1) + w * (N - 1) * (R * s.products + N * opens);
    } else if (s.products > 0) {
      c.messages = R * (N - 1);
      c.bytes = R * (N - 1) * (4 + w * s.products);
    }
    return c;
  }
  const uint64_t T = s.products + s.opens + s.product_opens;
  const uint64_t K = std::min<uint64_t>(T, N);
  c.rounds = T > 0 ? 2 : 1;
  c.messages = 2 * K * (N - 1);
  c.bytes = 2 * (N - 1) * (4 * K + w * T);
  if (!prss && s.products > 0) {  // [r]_t of the products: interactive random sharings
    const uint64_t T1 = static_cast<uint64_t>(t);
    const uint64_t B = (s.products + (N - T1) - 1) / (N - T1);
    c.rounds += 1;
    c.messages += N * (N - 1 - T1);
    c.bytes += N * (N - 1 - T1) * (4 + w * B);
  }
  return c;
}

}  // namespace privauction
