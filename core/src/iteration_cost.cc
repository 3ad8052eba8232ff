// The exact traffic of one steady-state bertsekas iteration (cost_model.h,
// BertsekasIterationCost): the sequence of engine rounds that auction_bertsekas.cc runs, each
// priced by FusedRoundCost (round_cost.h), plus the interactive random sharings of the
// preprocessing.
//
// Notation: N parties, t threshold, M padded size, S = 2 with reverse iterations (else 1),
// V = S M vectors of length M per argmax batch, D = max(M, T) the power-tuple degree (T =
// reverse_after, 0 without reverse), m = b - 1 mask bits for b = diff_bits. A round of shape
// (P, O, Q) reduces P products, opens O degree-t and Q degree-2t values. LTZ(n) is a
// comparison batch of n values: (0, n, 0), then the carry tree of BitLessThanPublic, one round
// per level of widths m, ceil(m / 2), ... > 1: (n floor(w / 2) (2, or 1 at the last level), 0, 0).
//
// Per iteration, C comparisons (BertsekasLtzPerIter) and R small-range inputs
// (BertsekasPowersPerIter: all pairs 2 S M^2, tournament 0; plus 3 with reverse, else 1):
//  1. preprocessing (PrepSupply::Ensure(1) makes exactly one iteration's material):
//     interactive randomness only: one random round, E = C m + R elements, I = C integers;
//     power levels h = 1, 2, 4, ... < D, R min(h, D - h) products each;
//     direct squares: (R min(1, D - 1), 0, C m), then the levels h >= 2 as (products, 0, 0);
//     reduced squares: (C m + R min(1, D - 1), 0, 0), (R max(0, min(2, D - 2)), C m, 0), then
//     the levels h >= 4.
//  2. best and runner-up of V vectors; all pairs: LTZ(V M (M - 1) / 2), then (0, V M + S - 1, 0);
//     tournament: per level LTZ(V c_l), (V p_l, 0, 0), and (V i_l, 0, 0) when i_l > 0 (c_l
//     comparisons, p_l products, i_l inner merges of one tree at level l), then with reverse
//     (0, 1, 0) for the stall test.
//  3. round 1: (2 M + M^2, 0, 0); with reverse (5 M + 2 M^2 + 1, 0, 0).
//  4. round 2: (M^2, 0, 0); with reverse (4 M^2 + M, 0, 0).
//  5. best of V vectors with V "no bid" tests riding along: all pairs LTZ(V M (M - 1) / 2 + V),
//     then (0, V M, 0); tournament as in 2 without runner-up (no inner merges), the V tests in
//     the first level's LTZ.
//  6. round 3: (S (2 M^2 + S M), 0, 0).
//  7. forward only: (0, 1, 0) [done]; with reverse (M^2 + 2 M, 0, 0), (0, 2, 0), (2, 0, 0).
//  8. the opening of [done]: (0, 1, 0).
// Rounds, frames and bytes are the sums over these rounds of FusedRoundCost and, without PRSS,
// InteractiveRandomCost.
//
// Malicious mode (CostShape::security): a product round also reduces each product's MAC, a
// round of sums (Sums below) one MAC per term, and the checks' rounds are counted by replaying
// the engine's check state on counts (CheckState; doc/protocols.md, "Malicious mode").
#include <algorithm>
#include <vector>

#include "privauction/argmax.h"
#include "privauction/cost_model.h"

namespace privauction {

namespace {

// Malicious mode (Security::kMalicious): what the engine holds for its checks, in counts,
// mirroring engine_verify.cc (CheckedRound, Verify, CheckCovered) so that the rounds its checks
// add, and the coin riding on a product round, are counted exactly. A steady-state iteration
// starts with nothing pending: the reveal of [done] before it ran Verify.
struct CheckState {
  size_t z = 0, rx = 0;             // recorded outputs and terms (check_z_, check_rx_)
  size_t covered_z = 0, covered_rx = 0;
  size_t dealt = 0, covered_dealt = 0;  // sharings checked for degree t (check_dealt_)
  size_t king = 0, king_opens = 0;  // values kings sent back; degree-t openings through kings
  bool older_pending = false;
  size_t pending() const { return rx + dealt + king + king_opens; }
  bool uncovered() const {
    return z > covered_z || dealt > covered_dealt || king > 0 || king_opens > 0;
  }
  void Cover() {
    covered_z = z;
    covered_rx = rx;
    covered_dealt = dealt;
  }
};

// Adds up the rounds of one iteration.
struct IterationCounter {
  Relay relay;
  bool prss;
  int n, t;
  size_t w;
  int mask_bits;  // m = b - 1
  bool malicious = false;
  // Malicious mode without PRSS (Engine::RandomIntegersFromBits): a mask's high part is made
  // of high_bits = kappa + 1 more random bits.
  int high_bits = 0;
  RoundCost total;
  CheckState check;

  static IterationCounter For(const CostShape& s, Relay relay) {
    const bool malicious = s.security == Security::kMalicious;
    IterationCounter c{relay, s.prss, s.parties, s.threshold, s.element_bytes, s.diff_bits - 1,
                       malicious, malicious && !s.prss ? s.kappa + 1 : 0, {}, {}};
    return c;
  }
  // Even N (N > 2t + 1) with the all-to-all relay: every reduced sharing is checked too
  // (Engine::RecordResharedIfNeeded).
  bool RecordsReshares() const { return relay == Relay::kAllToAll && n > 2 * t + 1; }

  // A multiplication round (Mul, MulAndOpenMasked, MulAndOpenProducts, OpenMasked): `products`
  // products reduced, `opens` degree-t and `product_opens` degree-2t values opened. In
  // malicious mode every product and degree-2t opening also reduces the MAC of its left factor.
  void Round(size_t products, size_t opens, size_t product_opens = 0) {
    if (!malicious) return RelayRound(products, opens, product_opens);
    EngineRound(2 * products + product_opens, opens, product_opens);
    Record(products + product_opens, products + product_opens);
  }
  // ReduceSums: `outputs` sums of `terms` products in all (malicious: one MAC per term).
  void Sums(size_t outputs, size_t terms) {
    if (!malicious) return RelayRound(outputs, 0);
    EngineRound(outputs + terms, 0, 0);
    Record(outputs, terms);
  }
  // Engine::Open (the reveal of [done]): malicious mode checks everything first and opens
  // all-to-all, whatever the relay.
  void Open(size_t count) {
    if (!malicious) return RelayRound(0, count);
    Verify();
    AllToAll(0, count, 0);
  }
  void Verify() {
    if (!malicious || check.pending() == 0) return;
    if (check.uncovered()) {  // a coin of its own
      AllToAll(0, 1, 0);
      CoinDeal();
      check.Cover();
    }
    CheckCovered();
  }
  // Engine::RandomElementsAndIntegers (malicious mode records the elements as dealt).
  void Random(size_t elements, size_t integers) {
    if (prss) return;
    total += InteractiveRandomCost(n, t, elements, integers, w);
    if (malicious) check.dealt += elements;
  }

 private:
  void RelayRound(size_t products, size_t opens, size_t product_opens = 0) {
    total += FusedRoundCost(relay, prss, n, t, RoundShape{products, opens, product_opens}, w);
    if (malicious && relay == Relay::kKing) {
      check.king += products + opens + product_opens;
      check.king_opens += opens;
      if (!prss) check.dealt += products;  // the products' [r]_t, dealt (Engine::Random)
    }
  }
  // Without PRSS the next check's coin and fresh values ride on the coin's round: each party
  // deals ceil(3 / (N - t)) seeded sharings, to its N - 1 - t peers past the seeded ones, in
  // frames the round sends anyway.
  void CoinDeal() {
    if (prss) return;
    const RoundCost deal = InteractiveRandomCost(n, t, 3, 0, w);
    total.bytes += deal.bytes - 4 * deal.messages;
  }
  void AllToAll(size_t products, size_t opens, size_t product_opens) {
    total += FusedRoundCost(Relay::kAllToAll, prss, n, t,
                            RoundShape{products, opens, product_opens}, w);
  }
  // Engine::CheckedRound with `local` local values.
  void EngineRound(size_t local, size_t opens, size_t product_opens) {
    const bool king = relay == Relay::kKing;
    if (opens + product_opens > 0 && check.older_pending) {
      if (king) {
        Verify();
      } else {
        CheckCovered();
      }
    }
    if (local == 0) return RelayRound(0, opens, product_opens);
    check.older_pending = check.pending() > 0;
    if (king || !check.uncovered()) {
      RelayRound(local, opens, product_opens);
    } else {
      RelayRound(local, opens + 1, product_opens);  // the coin rides along
      CoinDeal();
      check.Cover();
    }
    if (RecordsReshares()) check.dealt += local;
  }
  void Record(size_t outputs, size_t terms) {
    check.z += outputs;
    check.rx += terms;
    if (check.pending() > Engine::kMaxPendingChecks) Verify();
  }
  // Engine::CheckCovered: the reduction of T with the kings' checks opened, then the zero test.
  void CheckCovered() {
    const size_t products = check.covered_z, kings = check.king, opens = check.king_opens;
    const size_t inputs = check.covered_dealt;
    if (products == 0 && inputs == 0 && kings == 0) return;
    AllToAll(products > 0 ? 1 : 0,
             (inputs > 0 ? 1 : 0) + (opens > 0 ? 1 : 0) + (kings > 0 ? 1 : 0), 0);
    if (products > 0) AllToAll(0, 0, 1);
    check.z -= products;
    check.rx -= check.covered_rx;
    check.dealt -= inputs;
    check.covered_z = check.covered_rx = check.covered_dealt = 0;
    check.king = check.king_opens = 0;
    check.older_pending = false;
  }

 public:
  // PrepSupply::Ensure(1): `comparisons` masks of mask_bits random bits and a random integer,
  // power tuples of degree `degree` for `inputs` small-range values, the squares of the bits.
  void Preprocessing(size_t comparisons, size_t inputs, size_t degree, SquareOpening squares) {
    const size_t bits = comparisons * static_cast<size_t>(mask_bits + high_bits);
    Random(bits + inputs, high_bits > 0 ? 0 : comparisons);
    auto level = [&](size_t h) { return h < degree ? inputs * std::min(h, degree - h) : 0; };
    size_t h = 2;
    if (squares == SquareOpening::kDirect) {
      Round(level(1), 0, bits);
    } else {
      Round(bits + level(1), 0);
      Round(level(2), bits);
      h = 4;
    }
    for (; h < degree; h *= 2) Round(level(h), 0);
    Verify();  // malicious mode: the squares behind the bits, before any mask hides a value
  }
  // LessThanZero: the masked opening, then BitLessThanPublic's carry tree.
  void Ltz(size_t count) {
    Round(0, count);
    for (size_t width = static_cast<size_t>(mask_bits); width > 1; width = (width + 1) / 2) {
      const bool last = (width + 1) / 2 == 1;
      Round(count * (width / 2) * (last ? 1 : 2), 0);
    }
  }
  // TournamentTopTwo on `vectors` vectors of length `len`, `extra` LTZ values riding along.
  void Tournament(size_t vectors, size_t len, bool need_second, size_t extra) {
    std::vector<bool> leaf(len, true);
    std::vector<size_t> width(len, 1);  // one-hot length of each node
    bool extra_done = extra == 0;
    while (leaf.size() > 1) {
      size_t comparisons = 0, products = 0, inner = 0;
      std::vector<bool> next_leaf;
      std::vector<size_t> next_width;
      for (size_t j = 0; j + 1 < leaf.size(); j += 2) {
        const bool d1 = need_second && !leaf[j], d2 = need_second && !leaf[j + 1];
        comparisons += 1 + d1 + d2;
        products += 1 + width[j] + width[j + 1] + d1 + d2;
        if (need_second && !(leaf[j] && leaf[j + 1])) ++inner;
        next_leaf.push_back(false);
        next_width.push_back(width[j] + width[j + 1]);
      }
      if (leaf.size() % 2 == 1) {
        next_leaf.push_back(leaf.back());
        next_width.push_back(width.back());
      }
      Ltz(vectors * comparisons + (extra_done ? 0 : extra));
      extra_done = true;
      Round(vectors * products, 0);
      if (inner > 0) Sums(vectors * inner, 4 * vectors * inner);  // runner-up inner products
      leaf = std::move(next_leaf);
      width = std::move(next_width);
    }
    if (!extra_done) Ltz(extra);
  }
};

// The rectangular auction (R bidders, C items, forward only; auction_bertsekas.cc), with
// K = BertsekasComparisons comparisons, Z small-range inputs (all pairs 2 R C + 1: the rows'
// ranks, read twice, and the columns'; tournament 1: the done test) and D = C (all pairs) or R
// (tournament) the power-tuple degree:
//  1. preprocessing as in the square auction with K, Z and D;
//  2. best and runner-up of R rows of length C: all pairs LTZ(R C (C - 1) / 2), (0, R C, 0);
//     tournament as in the square auction;
//  3. round 1: (2 R + R C, 0, 0); 4. round 2: (R C, 0, 0);
//  5. best bid of C columns of length R with C no-bid tests: all pairs
//     LTZ(C R (R - 1) / 2 + C), (0, C R, 0); tournament with the tests in the first level;
//  6. round 3: (2 R C + C, 0, 0); 7. (0, 1, 0) [done]; 8. the opening of [done], (0, 1, 0).
RoundCost RectangularIterationCost(const CostShape& s, IterationCounter c, bool tournament,
                                   SquareOpening squares) {
  const size_t R = static_cast<size_t>(s.rows), C = static_cast<size_t>(s.cols), RC = R * C;
  const size_t K = BertsekasComparisons(
      s, tournament ? ArgmaxMethod::kTournament : ArgmaxMethod::kAllPairs);
  const size_t Z = (tournament ? 0 : 2 * RC) + 1;
  const size_t D = tournament ? R : C;
  c.Preprocessing(K, Z, D, squares);
  if (tournament) {
    c.Tournament(R, C, true, 0);
  } else {
    c.Ltz(R * (C * (C - 1) / 2));
    c.Round(0, RC);
  }
  const size_t picks = tournament ? 2 : 3;  // terms per (row, item) of rounds 1 and 3
  c.Sums(2 * R + RC, picks * RC);
  c.Round(RC, 0);
  if (tournament) {
    c.Tournament(C, R, false, C);
  } else {
    c.Ltz(C * (R * (R - 1) / 2) + C);
    c.Round(0, RC);
  }
  c.Sums(2 * RC + C, picks * RC);
  c.Round(0, 1);
  c.Open(1);
  return c.total;
}

// The comparisons' material of one clean-up iteration of the rectangular auction and of its
// start (auction_rectangular.cc, CleanUpLtzPerIter): the items' best and runner-up bidders with
// C tests [p > lambda], the 2 C + 1 offer, price and "nobody bids" tests, the bidders' best offers
// with R "no offer" tests, and lambda's minimum over the C items.
size_t CleanUpComparisons(size_t R, size_t C, bool tournament) {
  const std::vector<size_t> items(C, R), bidders(R, C), one(1, C);
  const size_t maxima = tournament ? TournamentComparisons(items, true) +
                                         TournamentComparisons(bidders, false) +
                                         TournamentComparisons(one, false)
                                   : PairwiseComparisons(items) + PairwiseComparisons(bidders) +
                                         PairwiseComparisons(one);
  return maxima + 3 * C + 1 + R;
}

// One clean-up iteration that is not the last (auction_rectangular.cc, CleanUpIteration), with
// K = CleanUpComparisons, Z small-range inputs (all pairs 3 R C + C, tournament 1) and degree
// D = C (all pairs) or 1 (tournament):
//  1. preprocessing with K, Z and D;
//  2. best and runner-up bidder of C items with the C tests [p > lambda]: all pairs
//     LTZ(C R (R - 1) / 2 + C), (0, C R, 0), then their values (2 C, 0, 0); tournament as in
//     the square auction with the tests in the first level;
//  3. bidding = unowned [p > lambda]: (C, 0, 0);
//  4. LTZ(2 C + 1); 5. the opening of [done], (0, 1, 0);
//  6. offer prices and offers (2 C, 0, 0); 7. (R C + C, 0, 0); 8. (2 R C, 0, 0);
//  9. best offer of R bidders with R "no offer" tests: all pairs LTZ(R C (C - 1) / 2 + R),
//     (0, R C, 0); tournament with the tests in the first level;
// 10. owners, prices and (all pairs) profits: (2 R C + C (+ R), 0, 0).
RoundCost CleanUpIterationCost(const CostShape& s, IterationCounter& c, bool tournament,
                               SquareOpening squares) {
  const size_t R = static_cast<size_t>(s.rows), C = static_cast<size_t>(s.cols), RC = R * C;
  c.Preprocessing(CleanUpComparisons(R, C, tournament), tournament ? 1 : 3 * RC + C,
                  tournament ? 1 : C, squares);
  if (tournament) {
    c.Tournament(C, R, true, C);
  } else {
    c.Ltz(C * (R * (R - 1) / 2) + C);
    c.Round(0, RC);
    c.Sums(2 * C, 2 * RC);
  }
  c.Round(C, 0);
  c.Ltz(2 * C + 1);
  c.Open(1);
  c.Round(2 * C, 0);
  c.Round(RC + C, 0);
  c.Round(2 * RC, 0);
  if (tournament) {
    c.Tournament(R, C, false, R);
  } else {
    c.Ltz(R * (C * (C - 1) / 2) + R);
    c.Round(0, RC);
  }
  c.Sums(2 * RC + C + (tournament ? 0 : R), (tournament ? 3 : 4) * RC);
  return c.total;
}

}  // namespace

RoundCost RectangularCleanUpIterationCost(const CostShape& s, Relay relay,
                                          const ProtocolVariants& v) {
  if (s.rows == 0) return RoundCost{};
  // Malicious mode: an iteration starts with the checks the one before left pending (its last
  // round reduces products), so the steady state is the second iteration of two.
  IterationCounter c = IterationCounter::For(s, relay);
  const bool tournament = v.argmax == ArgmaxMethod::kTournament;
  CleanUpIterationCost(s, c, tournament, v.squares);
  c.total = RoundCost{};
  CleanUpIterationCost(s, c, tournament, v.squares);
  return c.total;
}

RoundCost BertsekasIterationCost(const CostShape& s, Relay relay, const ProtocolVariants& v) {
  IterationCounter c = IterationCounter::For(s, relay);
  if (s.rows > 0) {
    return RectangularIterationCost(s, c, v.argmax == ArgmaxMethod::kTournament, v.squares);
  }
  const size_t M = static_cast<size_t>(s.M), MM = M * M, S = s.reverse ? 2 : 1, V = S * M;
  const size_t D = std::max<size_t>(M, s.reverse ? static_cast<size_t>(s.reverse_after) : 0);
  const bool tournament = v.argmax == ArgmaxMethod::kTournament;
  const std::vector<size_t> lengths(M, M);
  const size_t C = S * (tournament ? TournamentComparisons(lengths, true) +
                                         TournamentComparisons(lengths, false) + M
                                   : 2 * PairwiseComparisons(lengths) + M);
  const size_t R = (tournament ? 0 : 2 * S * MM) + (s.reverse ? 3 : 1);
  // 1. Preprocessing: random values, power levels, the squares of the mask bits.
  c.Preprocessing(C, R, D, v.squares);
  // 2. Best and runner-up of every row (and column, with reverse); the stall test rides along.
  const size_t pairs = V * (M * (M - 1) / 2);
  if (tournament) {
    c.Tournament(V, M, true, 0);
    if (s.reverse) c.Round(0, 1);
  } else {
    c.Ltz(pairs);
    c.Round(0, V * M + (s.reverse ? 1 : 0));
  }
  // 3, 4. Rounds 1 and 2.
  const size_t all_pairs = tournament ? 0 : 1, rev = s.reverse ? 1 : 0;
  c.Sums(s.reverse ? 5 * M + 2 * MM + 1 : 2 * M + MM,
         MM * (2 + all_pairs * (1 + rev)) + rev * (MM * (2 + all_pairs) + 1));
  c.Round(s.reverse ? 4 * MM + M : MM, 0);
  // 5. Best bid (and offer) with the "no bid" tests.
  if (tournament) {
    c.Tournament(V, M, false, V);
  } else {
    c.Ltz(pairs + V);
    c.Round(0, V * M);
  }
  // 6. Round 3; 7. the end-of-iteration tests; 8. the opening of [done].
  c.Sums(S * (2 * MM + S * M), MM * (2 + all_pairs + rev) + rev * MM * (3 + all_pairs));
  if (s.reverse) {
    c.Round(MM + 2 * M, 0);
    c.Round(0, 2);
    c.Round(2, 0);
  } else {
    c.Round(0, 1);
  }
  c.Open(1);
  return c.total;
}

}  // namespace privauction
