#include "privauction/cost_model.h"

#include <algorithm>
#include <vector>

#include "privauction/argmax.h"

namespace privauction {

namespace {

int CeilLog2(int x) {
  int l = 0;
  while ((1 << l) < x) ++l;
  return l;
}

}  // namespace

IterationEstimate EstimateIteration(const CostShape& s, Relay relay, const ProtocolVariants& v,
                                    const LinkModel& link) {
  const uint64_t N = static_cast<uint64_t>(s.parties), R = 2 * static_cast<uint64_t>(s.threshold) + 1;
  const uint64_t M = static_cast<uint64_t>(s.M), b = static_cast<uint64_t>(s.diff_bits);
  const bool king = relay == Relay::kKing;
  const bool direct = v.squares == SquareOpening::kDirect;
  // Without PRSS the king's [r]_t are dealt, seeded: N - 1 - t elements per dealer per N - t.
  // Zero sharings (degree N - 1, pairwise keys) cost no traffic.
  const uint64_t T = static_cast<uint64_t>(s.threshold);
  const uint64_t deal = king && !s.prss ? (N * (N - 1 - T) + (N - T) - 1) / (N - T) : 0;
  const uint64_t per_product = king ? 2 * (N - 1) + deal : R * (N - 1);
  const uint64_t per_open = king ? 2 * (N - 1) : N * (N - 1);
  const uint64_t per_bit = direct ? per_open : per_product + per_open;
  const uint64_t per_comparison = (b - 1) * per_bit + per_open + (2 * b - 5) * per_product;
  const uint64_t sides = s.reverse ? 2 : 1;
  const std::vector<size_t> lengths(s.M, s.M);
  IterationEstimate e;
  const uint64_t ltz_rounds = 1 + static_cast<uint64_t>(CeilLog2(s.diff_bits - 1));
  if (v.argmax == ArgmaxMethod::kTournament) {
    e.comparisons = sides * (TournamentComparisons(lengths, true) +
                             TournamentComparisons(lengths, false) + M);
    const uint64_t levels = static_cast<uint64_t>(CeilLog2(s.M));
    e.rounds = levels * (ltz_rounds + 2) + levels * (ltz_rounds + 1) + (s.reverse ? 1 : 0);
  } else {
    e.comparisons = sides * (2 * PairwiseComparisons(lengths) + M);
    e.rounds = 2 * (ltz_rounds + 1);
  }
  e.rounds += 6;  // the iteration's own product rounds and its end-of-iteration tests
  if (king) e.rounds *= s.prss ? 2 : 3;  // two hops, and the dealing round without PRSS
  e.bytes_total = e.comparisons * per_comparison * s.element_bytes;
  e.modelled_s = ModelledSeconds(link, e.rounds, e.bytes_total);
  return e;
}

VariantChoice ChooseVariants(const CostShape& s, const LinkModel& link) {
  VariantChoice best;
  bool first = true;
  for (Relay relay : {Relay::kAllToAll, Relay::kKing}) {
    for (ArgmaxMethod argmax : {ArgmaxMethod::kAllPairs, ArgmaxMethod::kTournament}) {
      ProtocolVariants v;
      v.argmax = argmax;
      v.squares = SquareOpening::kDirect;
      const IterationEstimate e = EstimateIteration(s, relay, v, link);
      if (first || e.modelled_s < best.per_iteration.modelled_s) {
        best = VariantChoice{relay, v, e};
        first = false;
      }
    }
  }
  return best;
}

CostShape AuctionCostShape(const AuctionParams& params, int n, int m, int parties, bool prss) {
  const int M = std::max(n, m);
  CostShape shape;
  shape.parties = parties;
  shape.threshold = (parties - 1) / 2;
  shape.M = M;
  shape.reverse = ResolveTuning(params.bertsekas, n, m).reverse_after > 0;
  shape.diff_bits = AuctionDiffBits(params, M);
  shape.prss = prss;
  return shape;
}

VariantChoice ResolveVariants(const CostShape& shape, const LinkModel& link,
                                      const VariantRequest& request) {
  VariantChoice choice = ChooseVariants(shape, link);
  if (request.relay) choice.relay = *request.relay;
  if (request.argmax) choice.variants.argmax = *request.argmax;
  if (request.squares) choice.variants.squares = *request.squares;
  choice.per_iteration = EstimateIteration(shape, choice.relay, choice.variants, link);
  return choice;
}

std::optional<Relay> RelayFromName(std::string_view name) {
  if (name == "all-to-all") return Relay::kAllToAll;
  if (name == "king") return Relay::kKing;
  return std::nullopt;
}
std::optional<ArgmaxMethod> ArgmaxFromName(std::string_view name) {
  if (name == "all-pairs") return ArgmaxMethod::kAllPairs;
  if (name == "tournament") return ArgmaxMethod::kTournament;
  return std::nullopt;
}
std::optional<SquareOpening> SquaresFromName(std::string_view name) {
  if (name == "reduced") return SquareOpening::kReduced;
  if (name == "direct") return SquareOpening::kDirect;
  return std::nullopt;
}

std::string VariantsText(Relay relay, const ProtocolVariants& v) {
  return "relay=" + RelayName(relay) + ",argmax=" + ArgmaxName(v.argmax) +
         ",squares=" + SquaresName(v.squares);
}

std::string RelayName(Relay r) { return r == Relay::kKing ? "king" : "all-to-all"; }
std::string ArgmaxName(ArgmaxMethod a) {
  return a == ArgmaxMethod::kTournament ? "tournament" : "all-pairs";
}
std::string SquaresName(SquareOpening s) { return s == SquareOpening::kDirect ? "direct" : "reduced"; }

}  // namespace privauction
