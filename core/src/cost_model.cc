#include "privauction/cost_model.h"

#include <algorithm>
#include <vector>

#include "privauction/argmax.h"

namespace privauction {

IterationEstimate EstimateIteration(const CostShape& s, Relay relay, const ProtocolVariants& v,
                                    const LinkModel& link) {
  IterationEstimate e;
  e.comparisons = BertsekasComparisons(s, v.argmax);
  const RoundCost exact = BertsekasIterationCost(s, relay, v);
  e.rounds = exact.rounds;
  e.bytes_total = exact.bytes;
  e.modelled_s = ModelledSeconds(link, e.rounds, e.bytes_total);
  return e;
}

uint64_t BertsekasComparisons(const CostShape& s, ArgmaxMethod argmax) {
  const bool tournament = argmax == ArgmaxMethod::kTournament;
  if (s.rows > 0) {  // R rows of length C with runner-up, C columns of length R, C no-bid tests
    const std::vector<size_t> rows(s.rows, s.cols), cols(s.cols, s.rows);
    return tournament ? TournamentComparisons(rows, true) + TournamentComparisons(cols, false) +
                            s.cols
                      : PairwiseComparisons(rows) + PairwiseComparisons(cols) + s.cols;
  }
  const uint64_t M = static_cast<uint64_t>(s.M), sides = s.reverse ? 2 : 1;
  const std::vector<size_t> lengths(s.M, s.M);
  return tournament ? sides * (TournamentComparisons(lengths, true) +
                               TournamentComparisons(lengths, false) + M)
                    : sides * (2 * PairwiseComparisons(lengths) + M);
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

CostShape AuctionCostShape(const AuctionParams& params, int n, int m, int parties, bool prss,
                           Security security) {
  const int M = std::max(n, m);
  CostShape shape;
  shape.parties = parties;
  shape.threshold = (parties - 1) / 2;
  shape.M = M;
  const BertsekasTuning tuning = ResolveTuning(params.bertsekas, n, m);
  shape.reverse_after = tuning.reverse_after;
  shape.reverse = shape.reverse_after > 0;
  if (params.algorithm == AuctionAlgorithm::kBertsekas && tuning.rectangular == 1) {
    shape.rows = std::min(n, m);
    shape.cols = M;
  }
  shape.diff_bits = AuctionDiffBits(params, n, m);
  shape.prss = prss;
  shape.security = security;
  shape.kappa = params.kappa;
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
std::string SecurityName(Security s) {
  return s == Security::kMalicious ? "malicious" : "semi-honest";
}
std::string SquaresName(SquareOpening s) { return s == SquareOpening::kDirect ? "direct" : "reduced"; }

}  // namespace privauction
