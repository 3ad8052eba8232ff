// The exact traffic of one Engine::FusedRound, from public sizes only: what the cost model of
// the auction adds up (doc/protocols.md, "Relay"). Tests check it against the engine's counters.
#pragma once

#include <cstddef>
#include <cstdint>

#include "privauction/engine.h"

namespace privauction {

struct RoundCost {
  uint64_t rounds = 0;    // engine rounds (a king round is two hops)
  uint64_t messages = 0;  // frames sent, all parties together
  uint64_t bytes = 0;     // payload bytes sent, all parties together (4-byte count per frame)
};

struct RoundShape {
  size_t products = 0;      // P: local degree-2t values reduced to degree t
  size_t opens = 0;         // O: degree-t values opened
  size_t product_opens = 0; // Q: degree-2t values opened
};

// With w = element bytes, R = 2t + 1 resharers, T = P + O + Q, K = min(T, N):
//   all-to-all, O + Q > 0:  1 round,  N (N - 1) frames,  4 N (N - 1) + w (N - 1) (R P + N (O + Q))
//   all-to-all, only P:     1 round,  R (N - 1) frames,  R (N - 1) (4 + w P)
//   king with PRSS:         2 rounds, 2 K (N - 1) frames, 2 (N - 1) (4 K + w T)
//   king without PRSS, P > 0 (the products' [r]_t dealt first as interactive random sharings,
//   B = ceil(P / (N - t)) per party, seeded: a dealer sends B shares to N - 1 - t peers): the
//   above plus 1 round, N (N - 1 - t) frames, N (N - 1 - t) (4 + w B)
// Zero sharings (degree N - 1, from the pairwise keys) cost nothing.
// An empty round (nothing at all) costs one round and no frames.
RoundCost FusedRoundCost(Relay relay, bool prss, int n, int t, const RoundShape& shape,
                         size_t element_bytes);

// One round of interactive random sharings (Engine::RandomElementsAndIntegers without PRSS):
// with B = ceil(E / (N - t)), every party deals B seeded sharings and parties 0..t also
// `integers` (I); a dealer of k > 0 values sends one frame of k shares to each of its N - 1 - t
// unseeded peers: 1 round, (N - 1 - t) [(t + 1) [B + I > 0] + (N - 1 - t) [B > 0]] frames,
// (N - 1 - t) [(t + 1) (4 + w (B + I)) [B + I > 0] + (N - 1 - t) (4 + w B) [B > 0]] bytes.
RoundCost InteractiveRandomCost(int n, int t, size_t elements, size_t integers,
                                size_t element_bytes);

RoundCost& operator+=(RoundCost& a, const RoundCost& b);

}  // namespace privauction
