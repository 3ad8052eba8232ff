// The cost model that chooses the protocol variants of a bertsekas auction (doc/protocols.md,
// "Choosing variants"): an estimate of one iteration's traffic and rounds for each variant,
// from the public shape only, priced on the link (link_model.h), and the cheapest picked.
//
// The estimate counts what dominates: the comparisons. Per comparison of b-bit differences,
// b - 1 mask bits (square trick), one masked opening and 2b - 5 carry-tree products; per
// element, FusedRoundCost's payload for its relay (all-to-all: (2t + 1)(N - 1) per product,
// N (N - 1) per opening; king: 2 (N - 1) for either). Rounds: every comparison batch costs
// 1 + ceil(log2(b - 1)) online rounds, all pairs two batches and a small-range round per side,
// the tournament ceil(log2 M) levels per side with one or two merge rounds each, plus about six
// rounds of the iteration's own products; a king round is two hops. The iteration count is the
// same for every variant (they compute the same thing), so the cheapest iteration is the
// cheapest auction.
#pragma once

#include <cstdint>
#include <string>

#include "privauction/auction.h"
#include "privauction/engine.h"
#include "privauction/link_model.h"

namespace privauction {

struct CostShape {
  int parties = 3;    // N
  int threshold = 1;  // t
  int M = 1;          // padded square size
  bool reverse = true;
  int diff_bits = 20;  // AuctionDiffBits
  bool prss = true;    // the engine will use PRSS (Engine::uses_prss)
  size_t element_bytes = 16;
};

struct IterationEstimate {
  uint64_t comparisons = 0;
  uint64_t rounds = 0;
  uint64_t bytes_total = 0;  // all parties
  double modelled_s = 0;     // on the link it was priced on
};

struct VariantChoice {
  Relay relay = Relay::kAllToAll;
  ProtocolVariants variants;
  IterationEstimate per_iteration;
};

IterationEstimate EstimateIteration(const CostShape& shape, Relay relay,
                                    const ProtocolVariants& v, const LinkModel& link);

// The variant of least modelled time per iteration on `link`. Squares are opened directly
// whenever PRSS is on (fewer bytes and rounds on every link); the king relay is a candidate only
// with PRSS (without it products would still be reshared).
VariantChoice ChooseVariants(const CostShape& shape, const LinkModel& link);

// "all-to-all" / "king", "all-pairs" / "tournament", "reduced" / "direct".
std::string RelayName(Relay r);
std::string ArgmaxName(ArgmaxMethod a);
std::string SquaresName(SquareOpening s);

}  // namespace privauction
