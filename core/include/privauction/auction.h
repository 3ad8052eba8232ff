// The secure auction: n robots (each a party with one private row of valuations for m public
// tasks) and h compute-only helpers find an optimal assignment on Shamir shares. See
// doc/auction.md for the algorithms step by step.
//
// Threat model: semi-honest, t < N/2 colluding parties, N = n + h >= 3. Nothing is opened but
// one bit per iteration ("done" for bertsekas, "match" for paper; none in fixed-iteration mode)
// and each robot's own task, to that robot. All other openings are masked (comparisons,
// small-range evaluations, the square trick) and independent of the inputs.
//
// Parties 0..n-1 are the robots, in order (robot i inputs row i); parties n..N-1 are helpers.
// Committee mode: the robots and helpers are the transport's endpoints in that order; the C
// committee members compute (t < C / 2) and the robots outside it are clients (RunAuctionClient).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "privauction/auction_plain.h"
#include "privauction/engine.h"
#include "privauction/preprocessing.h"

namespace privauction {

enum class AuctionAlgorithm { kBertsekas, kPaper };
enum class MatchTest { kExact, kSchwartzZippel };

// Statistical security of the masked openings: every one is within 2^-kappa of independent of
// the inputs, and an auction makes many (doc/threat-model.md, "Statistical distance per
// auction"). kMinKappa is the floor outside tests; kDefaultKappa keeps a 10 x 10 bertsekas
// auction run to the default iteration cap within 2^-40 in total.
inline constexpr int kMinKappa = 40;
inline constexpr int kDefaultKappa = 65;

// How each bertsekas iteration finds maxima (doc/auction.md, "Variants"). Both give the same
// values, positions (ties to the lowest index) and reveal log.
enum class ArgmaxMethod {
  // Ranks from all pairwise comparisons in one batch, read by small-range evaluation:
  // M (M - 1) / 2 comparisons per vector of length M and few rounds.
  kAllPairs,
  // Tournament trees (argmax.h, TournamentTopTwo): about M to 2M comparisons per vector, a
  // comparison and one or two multiplication rounds per level.
  kTournament,
};

// The protocol choices that change traffic but not results. ChooseVariants (cost_model.h)
// picks them, with the engine's relay, from the public shape and the link.
struct ProtocolVariants {
  ArgmaxMethod argmax = ArgmaxMethod::kAllPairs;
  SquareOpening squares = SquareOpening::kReduced;
};

struct AuctionParams {
  AuctionAlgorithm algorithm = AuctionAlgorithm::kBertsekas;
  int ell = 32;    // valuations are signed ell-bit integers (public)
  // The auction runs at the bit length the values need, computed on shares after the input and
  // opened (DeriveValueBits over the extents every robot deals after its row: only that number
  // is revealed); `ell` is then its ceiling, the range every row is checked against. Needs the
  // default epsilon schedule (no epsilon_scaled).
  bool derive_ell = false;
  int kappa = kDefaultKappa;  // statistical security of masked openings, >= kMinKappa
  // bertsekas: epsilon scaling. If `epsilon_scaled` is nonempty it is used as the schedule
  // (scaled units, last entry 1), else EpsilonSchedule(M, ell, schedule).
  EpsilonScheduleParams schedule;
  std::vector<int64_t> epsilon_scaled;
  // bertsekas: start prices and reverse iterations (auction_plain.h).
  BertsekasTuning bertsekas;
  // paper: the increment that replaces a gap of at most 1, in original units.
  int64_t epsilon = 1;
  MatchTest match = MatchTest::kExact;
  int sz_trials = 1;
  bool sz_full_field = false;
  int perturbation_bits = 8;  // paper: fresh random tie-breaking noise in [0, 2^r) per iteration
  int max_iterations = 10000;
  int fixed_iterations = 0;  // > 0: run exactly this many iterations, open no done bits
  ProtocolVariants variants;
  // Not a parameter but an observer (no proposal or comparison reads it): when set, the auction
  // stores in it the iterations it has begun, so that another thread can show progress while it
  // runs and a failed auction still reports how far it got. The caller owns the counter.
  std::atomic<int>* progress_iterations = nullptr;
  // Test hooks, LevelDB style: for tests and privauction-sim only, never set from any
  // configuration. A session between daemons refuses parameters with any hook set
  // (HasTestHooks; privauctiond::net::RefuseTestHooks at session set-up).
  struct TestHooks {
    // Open the paper's secret tie-breaking noise of every iteration (a logged reveal) so that a
    // plaintext reference can replay the run.
    bool reveal_perturbation = false;
    // With reveal_perturbation: called with each iteration's opened noise as soon as it is
    // opened, so that a test can replay even a run that fails (e.g. at the iteration cap).
    std::function<void(const std::vector<std::vector<int64_t>>&)> noise_sink;
    // Accept kappa below kMinKappa (tests of small fields only).
    bool allow_small_kappa = false;
  };
  TestHooks test_hooks;
};

struct AuctionShape {
  int robots = 0;   // n: parties 0..n-1
  int tasks = 0;    // m
};

struct AuctionOutcome {
  // For a robot: its task in [0, m), or nullopt for "no task" (matched to a padding task).
  // Helpers: always nullopt.
  std::optional<int> task;
  int iterations = 0;
  // The value range the auction ran at: p.ell, or with p.derive_ell the derived one (0 for a
  // committee client, which does not take part in the derivation).
  int value_bits = 0;
  // paper with test_hooks.reveal_perturbation: the noise matrix of every iteration.
  std::vector<std::vector<std::vector<int64_t>>> perturbations;
};

// True when any of p.test_hooks is set.
bool HasTestHooks(const AuctionParams& p);

// Public checks, before anything is shared: shape, parameters (kappa >= kMinKappa unless
// test_hooks.allow_small_kappa), field size (p > 2^(bits + kappa + 2) for the compared bit
// length, and room for the masks). InvalidArgument with a message naming the problem (e.g.
// t = 0: add a helper peer).
Status CheckAuctionSetup(const Engine& e, const AuctionShape& shape, const AuctionParams& p);

// Runs the whole auction on every party. `my_row` is this robot's row of m valuations (empty
// for helpers); a robot's invalid row fails here before sharing, and aborts the session.
// Errors: InvalidArgument, ResourceExhausted (iteration cap, or fixed iterations not enough),
// Aborted (transport failures).
Result<AuctionOutcome> RunAuction(Engine& e, const AuctionShape& shape, const AuctionParams& p,
                                  const std::vector<int64_t>& my_row);

// Committee mode (committee.h): robot `client.self()` outside the committee deals its row to the
// committee and waits for its task (and the public iteration count). The committee's members
// call RunAuction with an engine whose EngineOptions::committee names them; robots are still
// transport indices 0..n-1, members may be robots or helpers. An invalid row aborts the session
// before anything is sent.
class CommitteeClient;
Result<AuctionOutcome> RunAuctionClient(CommitteeClient& client, const AuctionShape& shape,
                                        const AuctionParams& p, const std::vector<int64_t>& my_row);

// Bit length of the differences the auction compares, for the given public parameters and
// shape (n robots, m tasks).
int AuctionDiffBits(const AuctionParams& p, int n, int m);

// The bertsekas epsilon schedule (units of 1/(M+1) original units) of an n x m auction:
// p.epsilon_scaled if set, else EpsilonSchedule for the shape and its resolved tuning.
std::vector<int64_t> BertsekasEpsilons(const AuctionParams& p, int n, int m);

}  // namespace privauction
