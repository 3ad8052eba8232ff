// The cost model that chooses the protocol variants of a bertsekas auction (doc/protocols.md,
// "Choosing variants"): one iteration's traffic and rounds for each variant,
// from the public shape only, priced on the link (link_model.h), and the cheapest picked.
//
// The traffic and rounds of an iteration are exact (BertsekasIterationCost: the engine rounds
// one steady-state iteration runs, each priced by FusedRoundCost). The iteration count is the
// same for every variant (they compute the same thing), so the cheapest iteration is the
// cheapest auction.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "privauction/auction.h"
#include "privauction/engine.h"
#include "privauction/link_model.h"
#include "privauction/round_cost.h"

namespace privauction {

struct CostShape {
  int parties = 3;    // N
  int threshold = 1;  // t
  int M = 1;          // padded square size (the rectangular auction: max(n, m))
  // The rectangular auction (BertsekasTuning::rectangular): R = min(n, m) bidders for
  // C = max(n, m) items, forward iterations only. 0: the square (padded) auction.
  int rows = 0;
  int cols = 0;
  bool reverse = true;
  int reverse_after = 0;  // T (with reverse on): the power tuples have degree D = max(M, T)
  int diff_bits = 20;  // AuctionDiffBits
  bool prss = true;    // the engine will use PRSS (Engine::uses_prss)
  // Malicious mode adds the MACs' reductions and the checks' rounds (iteration_cost.cc).
  Security security = Security::kSemiHonest;
  int kappa = 40;  // statistical security: malicious mode without PRSS makes masks from bits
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

// The exact traffic of one steady-state bertsekas iteration (preprocessing, the iteration's
// rounds and the opening of [done]) in an auction that stops when done (fixed_iterations = 0):
// engine rounds (a king round counts two), frames and payload bytes of all parties together.
// The formula is in iteration_cost.cc and doc/protocols.md ("Choosing variants"); tests check
// it against the engine's counters (tests/core/iteration_cost_test.cc).
RoundCost BertsekasIterationCost(const CostShape& shape, Relay relay, const ProtocolVariants& v);

// The exact traffic of one iteration of the rectangular auction's reverse clean-up (rows > 0;
// it runs only after a price war, when the quick phase did not finish: doc/auction.md,
// "Rectangular shapes"), an iteration that is not the last (the last stops after the opening of
// [done], step 5 of the formula in iteration_cost.cc). Zero for a square shape.
RoundCost RectangularCleanUpIterationCost(const CostShape& shape, Relay relay,
                                          const ProtocolVariants& v);

// The comparisons of one iteration (BertsekasLtzPerIter in the auction), square or rectangular.
uint64_t BertsekasComparisons(const CostShape& shape, ArgmaxMethod argmax);

IterationEstimate EstimateIteration(const CostShape& shape, Relay relay,
                                    const ProtocolVariants& v, const LinkModel& link);

// The variant of least modelled time per iteration on `link`. Squares are always opened
// directly (fewer bytes and rounds on every link). Without PRSS the king relay deals the
// products' [r]_t in one more round, which the exact cost counts.
VariantChoice ChooseVariants(const CostShape& shape, const LinkModel& link);

// The public shape of a bertsekas auction of n robots and m tasks among `parties` parties, as
// the cost model sees it (the tuning resolved as the auction will resolve it).
CostShape AuctionCostShape(const AuctionParams& params, int n, int m, int parties, bool prss,
                           Security security = Security::kSemiHonest);

// What a caller asks for: each choice fixed, or nullopt for the cost model's choice ("auto").
struct VariantRequest {
  std::optional<Relay> relay;
  std::optional<ArgmaxMethod> argmax;
  std::optional<SquareOpening> squares;
  bool automatic() const { return !relay && !argmax && !squares; }
};

// ChooseVariants, then the request's fixed choices over it; per_iteration is the estimate of
// what was chosen. Every combination runs (degree-2t openings take their zero sharings from
// the engine's pool in every mode).
VariantChoice ResolveVariants(const CostShape& shape, const LinkModel& link,
                                      const VariantRequest& request);

// "all-to-all" / "king", "all-pairs" / "tournament", "reduced" / "direct"; and back (nullopt
// for any other name).
std::string RelayName(Relay r);
std::string ArgmaxName(ArgmaxMethod a);
std::string SquaresName(SquareOpening s);
std::string SecurityName(Security s);  // "semi-honest" / "malicious"
std::optional<Relay> RelayFromName(std::string_view name);
std::optional<ArgmaxMethod> ArgmaxFromName(std::string_view name);
std::optional<SquareOpening> SquaresFromName(std::string_view name);
// "relay=king,argmax=tournament,squares=direct": how a session proposal names them.
std::string VariantsText(Relay relay, const ProtocolVariants& v);

}  // namespace privauction
