// Engine: one party's view of an MPC session over Shamir shares.
//
// Secure against t < N/2 passive (semi-honest) corruptions, assuming authenticated and
// confidential links (the Transport). Every method that communicates is one round: it sends to
// the peers it must, then receives from them, under the session's receive deadline. All
// parties must call the same sequence of methods with the same sizes (the protocols in
// protocols.h are data-oblivious, so they do).
//
// Failure: a timeout, a malformed frame, an inconsistent opening or a lost link ends the
// session with one agreed abort. The detecting party broadcasts an abort frame; every party
// then collects the abort frames for a short grace period and reports the least (step, culprit,
// cause) it has seen, so all parties that hear each other report the same Status::Aborted. After
// an abort every method returns that same status.
//
// Accounting: rounds, messages and bytes are counted per party, and so is the keystream drawn
// from the PRFs and the party's Prg (EngineStats); every reveal (Open, OpenTo) is
// logged by label, receiver and count, never by value. Masked openings inside comparisons
// (OpenMasked) are not reveals: they are statistically independent of the inputs.
//
// Thread affinity: an Engine is used by one thread at a time.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "privauction/field.h"
#include "privauction/prss.h"
#include "privauction/random.h"
#include "privauction/seeded_sharing.h"
#include "privauction/shamir.h"
#include "privauction/status.h"
#include "privauction/transport.h"

namespace privauction {

using Shares = std::vector<Fp>;

// [a_k + b_k] for all k: local (sharing is linear). a and b have the same length.
Shares AddShares(const Field& f, const Shares& a, const Shares& b);

// Sums of products to reduce in one round (Engine::ReduceSums): output o is the sum of a * b
// over the terms added to it, such as inner products. The local sums cost one reshare per
// output whatever the number of terms; in malicious mode each left factor a also gets its
// [r a] reduced (one more element per factor) so that Verify can check the sum. A left factor
// that appears in several terms (a row of an inner product used for every column) is best
// registered once with Factor and used with AddTerm: its [r a] is then reduced once.
class ProductSums {
 public:
  ProductSums(const Field& f, size_t outputs, bool keep_terms)
      : f_(f), local_(outputs, f.Zero()), keep_terms_(keep_terms) {}
  ProductSums(ProductSums&&) = default;
  ProductSums(const ProductSums&) = delete;
  ProductSums& operator=(const ProductSums&) = delete;
  // The sums and factors are products of shares of secrets: wiped like them.
  ~ProductSums() {
    SecureWipe(local_);
    SecureWipe(a_);
    SecureWipe(b_);
  }
  // Adds a * b to output `out` (a term with a left factor of its own).
  void Add(size_t out, Fp a, Fp b) {
    local_[out] = f_.Add(local_[out], f_.Mul(a, b));
    if (keep_terms_) {
      factor_of_.push_back(static_cast<uint32_t>(a_.size()));
      a_.push_back(a);
      out_.push_back(static_cast<uint32_t>(out));
      b_.push_back(b);
    }
  }
  // A new output (index returned), for sums built one after another.
  size_t NewOutput() {
    local_.push_back(f_.Zero());
    return local_.size() - 1;
  }
  // Registers a left factor for AddTerm; returns its handle.
  size_t Factor(Fp a) {
    a_.push_back(a);
    return a_.size() - 1;
  }
  // Adds a_factor * b to output `out`.
  void AddTerm(size_t out, size_t factor, Fp b) {
    local_[out] = f_.Add(local_[out], f_.Mul(a_[factor], b));
    if (keep_terms_) {
      factor_of_.push_back(static_cast<uint32_t>(factor));
      out_.push_back(static_cast<uint32_t>(out));
      b_.push_back(b);
    }
  }
  size_t outputs() const { return local_.size(); }
  size_t terms() const { return out_.size(); }
  // Left factors whose [r a] malicious mode reduces (0 in semi-honest mode).
  size_t factors() const { return keep_terms_ ? a_.size() : 0; }

 private:
  friend class Engine;
  const Field& f_;
  Shares local_;
  bool keep_terms_;
  std::vector<uint32_t> out_, factor_of_;  // per term
  Shares a_;                               // per factor
  Shares b_;                               // per term
};

// The revision of what the engine sends (set-up frames, seeded dealing, zero sharings, round
// layouts). Session proposals carry it (`param.engine`), so that parties of different versions
// refuse the session at set-up, naming the field, instead of failing inside the engine. Bump it
// with every change to the engine's frames or protocols. 2: pairwise keys in the set-up frame,
// degree-(N - 1) zero sharings, seeded interactive randomness. 3: abort frames carry their
// reporter (wire.h, abort version 2). 4: the rectangular auction. 5: its quick phase, scaled
// phases and reverse clean-up. 6: square auctions with forward iterations only compare 3 bits
// fewer (BertsekasCompareBits). 7: malicious security (Security::kMalicious: the set-up probe,
// Verify's rounds, abort cause 10 = kIntegrity). 8: malicious mode in committee mode (the
// clients' rows join the input check) and in the paper's auction (its sums made by ProductSums).
// 9: malicious mode in the Schwartz-Zippel match test (the determinant's products made by
// ProductSums, each shared left factor's [r a] reduced once). 10: malicious mode without PRSS
// (the set-up's dealing of the MAC key and the first check's randomness, the next check's
// riding on each coin round, masks' high parts from bits) and, with N > 2t + 1 on the
// all-to-all relay, the reduced sharings in the input check (one more opened element).
inline constexpr int kEngineRevision = 10;

enum class RandomnessMode {
  kAuto,         // PRSS while each party holds at most prss_max_keys keys, else interactive
  kPrss,         // pseudo-random secret sharing: no communication per random value
  kInteractive,  // t + 1 parties each share a random value, summed: one round per batch
};

// How shares travel in a round that reduces products or opens values (doc/protocols.md,
// "Relay").
enum class Relay {
  // Every party sends its shares to every party (openings), and 2t + 1 parties reshare each
  // product to all: one hop; N (N - 1) elements per opened value, (2t + 1) (N - 1) per product.
  kAllToAll,
  // Damgard-Nielsen (CRYPTO 2007): element g of a round has a king, party (g + rotation) mod N.
  // Every party sends its share to the king; the king reconstructs and sends the value to every
  // party: two hops, 2 (N - 1) elements per value. A product [xy] is opened as xy + r from
  // all N shares of xy + [r]_t + [0]_(N-1), with [r]_t random (PRSS; without PRSS, N >= 13,
  // interactive random sharings in one more round before the two hops) and [0]_(N-1) a zero
  // sharing of degree N - 1 from the pairwise keys (no communication); then
  // [xy]_t = (xy + r) - [r]_t.
  kKing,
};

// Which corruptions the engine withstands (doc/threat-model.md, "Malicious security").
enum class Security {
  // Up to t < N/2 parties that follow the protocol and pool what they see (the default).
  kSemiHonest,
  // Up to t < N/2 parties that deviate at will: security with abort. Every product is
  // verified (Chida, Genkin, Hamada, Ikarashi, Kikuchi, Lindell, Nof, CRYPTO 2018: a secret
  // key [r] and a random linear combination of r * z - (r x) * y over the products, zero-tested
  // without opening r), every dealt input is checked to lie on one degree-t polynomial, and
  // every opening is checked against all N shares. Verify runs the checks; Open, OpenTo,
  // OpenToEach and SendClientOutputs run it first, so nothing is revealed from an unverified
  // product, and every round that opens a masked value first checks the products older than
  // the latest product round (a statistical mask does not hide an error times a secret).
  // Products the engine cannot see the factors of (Reshare, FusedRound of local products) are
  // refused. With the king relay, what kings send back is checked too (every
  // party must have got the same values, and each opening must match its shares). Needs PRSS.
  kMalicious,
};

// Test hook (tests and privauction-sim only; the daemon never sets it): this party cheats
// once, at the `occurrence`-th round (from 0) of `phase` it takes part in, by adding `delta` to
// element (`element` mod the count) of what it sends to `victim` (-1: to every receiver) or, for
// the product phases with victim -1, of its local product before it reshares it (the additive
// attack no opening sees). doc/threat-model.md, "Malicious security".
enum class CheatPhase {
  kNone,
  kInput,    // the input round (to one receiver: an own row with inconsistent shares)
  kMul,      // Mul / MulAndOpenMasked / MulAndOpenProducts products
  kReshare,  // ReduceSums (inner products and other sums of products)
  kOpen,     // degree-t openings (OpenMasked, Open, the checks' coin)
  kBits,     // degree-2t openings (OpenProducts: the squares behind random bits)
  kOutput,   // OpenTo / OpenToEach shares to their receiver
  kKing,     // the king relay's second hop: the values a king sends back
  kMatch,    // the reveals (Open): the match test's bit (paper), [done] and [finished]
             // (bertsekas), the derived value range
};
// "input", "mul", "reshare", "open", "bits", "output", "king", "match" (the test hooks' names).
const char* CheatPhaseName(CheatPhase phase);
std::optional<CheatPhase> CheatPhaseFromName(std::string_view name);
struct TestCheat {
  CheatPhase phase = CheatPhase::kNone;
  uint64_t occurrence = 0;
  uint64_t element = 0;
  uint64_t delta = 1;
  int victim = -1;
};

struct EngineOptions {
  uint64_t session = 1;
  // Ceiling on one round's wait for a peer. It is not the failure detector: a transport that
  // can see its peers (the TLS mesh) ends a wait sooner, with Unavailable when the peer is dead
  // (link down, or silent past dead_after) and DeadlineExceeded when it is alive but stuck at
  // one step past the progress bound (doc/threat-model.md, "Failures"). The in-memory transport
  // has no such signals, so there this is what ends a wait for a frame that never comes.
  std::chrono::milliseconds receive_timeout{10000};
  std::chrono::milliseconds abort_grace{200};
  RandomnessMode randomness = RandomnessMode::kAuto;
  // Largest C(N - 1, t) for which kAuto uses PRSS. PRSS costs each party about 16 ns per key
  // per random value (bench/prss_bench); interactive sharing costs a round and (N - 1) * 16
  // bytes per value per contributor. On a few-MB/s Wi-Fi link PRSS stays cheaper up to about
  // N = 12 (C(11, 5) = 462 keys) even on a Pi-class CPU; see doc/protocols.md.
  uint64_t prss_max_keys = 462;
  // Check every degree-t opening against all N shares (detects corrupted shares when
  // N > t + 1; with the king relay the king checks). Openings of degree-2t values are made at
  // degree N - 1 and have no redundant share to check.
  bool check_openings = true;
  Relay relay = Relay::kAllToAll;
  // Committee mode (committee.h): the transport indices of the engine's parties, ascending;
  // party k is endpoint committee[k]. Empty: every endpoint of the transport is a party, with
  // the same index. The other endpoints are clients: they deal inputs to the committee
  // (ReceiveClientInputs) and receive outputs from it (SendClientOutputs), nothing else.
  std::vector<int> committee;
  // The cipher of the keyed PRFs (PRSS, seeded sharings, zero sharings): the same on every
  // party of a session (the daemon carries it in the session proposal, `param.prf`). The
  // engine's Prg is the caller's; make it of the same kind (Prg::FromSystem(kind)) so that
  // one cipher does all the work.
  PrfKind prf = PrfKind::kAes128;
  Security security = Security::kSemiHonest;
  TestCheat test_cheat;  // a test hook: see TestCheat
};

struct EngineStats {
  uint64_t rounds = 0;
  uint64_t messages_sent = 0;
  uint64_t bytes_sent = 0;
  uint64_t messages_received = 0;
  uint64_t bytes_received = 0;
  uint64_t random_elements = 0;
  // Keystream bytes of the keyed PRFs: PRSS (random values and integers), the pairwise keys'
  // PRFs (seeded sharings, zero sharings). In GF(2^127 - 1) 16 bytes per PRF output.
  uint64_t prf_bytes = 0;
  // Bytes drawn from the party's own Prg since the engine was made: its Shamir sharings
  // (inputs, reshares), the keys it deals at set-up, the random values it deals.
  uint64_t prg_bytes = 0;
  // Committee mode: clients whose output could not be sent (SendClientOutputs).
  uint64_t outputs_dropped = 0;
  // Malicious security: checks run (Verify with something pending) and the products and
  // dealt inputs they covered.
  uint64_t verifications = 0;
  uint64_t verified_products = 0;
  uint64_t verified_inputs = 0;
  // The test hook TestCheat: 1 once it has changed something this party sent, and the rounds
  // of its phase this party has taken part in.
  uint64_t test_cheats = 0;
  uint64_t test_cheat_rounds = 0;
};

// What one named part of a session cost this party (Engine::SetCostPhase): for reports only,
// the protocol never reads it.
struct PhaseCost {
  std::string phase;
  uint64_t rounds = 0;
  uint64_t messages_sent = 0;
  uint64_t bytes_sent = 0;
};

// Receivers and clients are transport indices (in all-robots mode the same as party indices).
struct RevealRecord {
  std::string label;
  int to = -1;  // -1: to all parties; a client input: the client that dealt it
  uint64_t count = 0;
  // A client's input, dealt to the committee (committee mode): recorded, but nothing is opened.
  bool input = false;
};

class Engine {
 public:
  Engine(const Shamir& shamir, Transport& transport, Prg& rng, EngineOptions options);
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;
  ~Engine();

  const Field& field() const { return shamir_.field(); }
  const Shamir& shamir() const { return shamir_; }
  // This party's index among the engine's parties (-1: the transport's endpoint is not one).
  int self() const { return self_; }
  // The transport index of party k (committee mode: EngineOptions::committee[k]).
  int endpoint(int party) const { return endpoints_[party]; }
  const std::vector<int>& endpoints() const { return endpoints_; }
  // Endpoints of the transport: parties and (committee mode) clients.
  int endpoint_count() const { return transport_.parties(); }
  bool committee_mode() const { return parties() < endpoint_count(); }
  int parties() const { return shamir_.parties(); }
  int threshold() const { return shamir_.threshold(); }
  uint64_t session() const { return options_.session; }
  bool uses_prss() const { return use_prss_; }
  // Whether an engine with these options among `parties` parties at threshold t uses PRSS.
  static bool WouldUsePrss(const EngineOptions& options, int parties, int t);
  Relay relay() const { return options_.relay; }
  // Session set-up, one round: agrees the PRSS keys over the transport (when PRSS is used) and
  // gives every ordered pair of parties a key for seeded dealing (seeded_sharing.h). Must be
  // called once, by every party, before anything else.
  Status Setup();

  // Every party secret-shares its own private values in one round. counts[i] is how many values
  // party i inputs (public); `mine` holds counts[self()] values. Returns the shares of party i's
  // values at index i.
  Result<std::vector<Shares>> Input(const std::vector<size_t>& counts, const std::vector<Fp>& mine);

  // [a_k * b_k] for all k: local products and one degree-reduction round.
  Result<Shares> Mul(const Shares& a, const Shares& b);
  // Degree reduction of local degree-2t values (products, or sums of products such as inner
  // products): one round, one reshare per value.
  Result<Shares> Reshare(const Shares& local_products);

  // One round (two hops with the king relay) that does all three: degree reduction of
  // `local_products` (as Reshare), a masked opening of `to_open` (as OpenMasked), and a masked
  // opening of the local degree-2t values `local_to_open` (e.g. squares r_i^2), each first
  // re-randomised with a zero sharing of degree N - 1 so that the N opened shares say nothing
  // beyond the value. Lets independent steps share a round.
  struct FusedResult {
    Shares products;
    std::vector<Fp> opened;
    std::vector<Fp> opened_products;
  };
  Result<FusedResult> FusedRound(const Shares& local_products, const Shares& to_open,
                                 const Shares& local_to_open = {});
  // Mul and OpenMasked in one round.
  Result<FusedResult> MulAndOpenMasked(const Shares& a, const Shares& b, const Shares& to_open);
  // A ProductSums for this engine (keeping the terms in malicious mode).
  ProductSums Sums(size_t outputs) const {
    return ProductSums(field(), outputs, options_.security == Security::kMalicious);
  }
  // The reduced sums, one round (with `to_open` opened masked in the same round, as
  // MulAndOpenMasked). Verified like products in malicious mode.
  Result<FusedResult> ReduceSums(const ProductSums& sums, const Shares& to_open = {});
  Result<Shares> ReshareSums(const ProductSums& sums) {
    PA_ASSIGN_OR_RETURN(FusedResult r, ReduceSums(sums));
    return std::move(r.products);
  }
  // The values a_k * b_k, opened from their degree-2t local products re-randomised with a zero
  // sharing (as FusedRound's local_to_open): one round. For statistically masked products
  // only, such as the squares of random values behind random bits. Verified like a product in
  // malicious mode.
  Result<std::vector<Fp>> OpenProducts(const Shares& a, const Shares& b);
  // Mul of (a, b) and OpenProducts of (c, d) in one round: `products` and `opened_products`.
  Result<FusedResult> MulAndOpenProducts(const Shares& a, const Shares& b, const Shares& c,
                                         const Shares& d);

  // Malicious security (Security::kMalicious): checks every product made and every input dealt
  // and not yet checked, two or three rounds (a public coin, unless the latest product round
  // opened one after everything pending; the reduced random linear combination of the product
  // checks, with the opening of a masked random combination of the inputs; the zero test of
  // that combination times a random value). Fails the session with
  // "integrity check failed at <phase>: ..." when a party deviated. A no-op (no rounds) in
  // semi-honest mode or with nothing pending; every party must call it at the same points.
  Status Verify(std::string_view phase);
  // Names where the protocol is ("iteration 7"), for integrity failures: those found in
  // openings say it, and Verify's own phase is said after it ("iteration 7, the reveal of
  // done").
  void SetPhase(std::string_view phase) {
    context_ = phase;
    phase_ = phase;
  }
  Security security() const { return options_.security; }
  // Products and inputs waiting for Verify.
  size_t pending_checks() const {
    return check_rx_.size() + check_dealt_.size() + check_king_.size() + check_open_x_.size();
  }
  // What a party keeps for one check: about 3 elements per product term, 1 per dealt share
  // (16 bytes each). Past this many, Mul verifies on its own (at the same point on every party: the
  // sizes are public), so a long phase cannot make the engine hold more.
  static constexpr size_t kMaxPendingChecks = size_t{1} << 18;

  // Committee mode. The shares of `count` values from each of `clients` (transport indices of
  // clients), dealt by them at kClientInputStep (committee.h); logged as a client input each.
  // No round: it waits for the clients' frames under the receive deadline, and a client that
  // is lost or sends a malformed frame aborts the session naming it.
  Result<std::vector<Shares>> ReceiveClientInputs(const std::vector<int>& clients, size_t count);
  // Sends this party's shares per_client[k], then `public_values`, to clients[k] at
  // kClientOutputStep; logged as a reveal of per_client[k] to that client. Only the client can
  // reconstruct (it gets all C shares); no round. A client the transport cannot reach (its link
  // down) loses its output and is counted in EngineStats::outputs_dropped; the others go on.
  Status SendClientOutputs(const std::vector<int>& clients, const std::vector<Shares>& per_client,
                           const std::vector<Fp>& public_values, std::string_view label);

  // Reveal to every party (logged as a reveal under `label`).
  Result<std::vector<Fp>> Open(const Shares& a, std::string_view label);
  // Reveal to one party only (logged); every other party gets an empty vector.
  Result<std::vector<Fp>> OpenTo(int receiver, const Shares& a, std::string_view label);
  // Private outputs for several parties in one round: per_receiver[r] is opened to party r only
  // (logged as one reveal per nonempty receiver). Returns this party's own values.
  Result<std::vector<Fp>> OpenToEach(const std::vector<Shares>& per_receiver,
                                     std::string_view label);
  // Open a statistically masked value inside a protocol (not a reveal, not logged).
  Result<std::vector<Fp>> OpenMasked(const Shares& a);

  // Shares of `count` uniformly random field elements (PRSS: no communication; interactive:
  // one round in which every party deals ceil(count / (N - t)) seeded sharings and a
  // Vandermonde matrix extracts N - t per N dealt: Damgard-Nielsen).
  Result<Shares> Random(size_t count);
  // Shares of `count` random integers: uniform in a window of 2^bits values to any coalition of
  // t parties, and in [0, 2^(bits + RandomIntegerSlackBits())) as integers (PRSS: sum over
  // C(N, t) coalitions; interactive: sum over t + 1 contributors, each a seeded sharing).
  Result<Shares> RandomIntegers(size_t count, int bits);
  // Both at once: one round for both in interactive mode, none with PRSS.
  Result<std::pair<Shares, Shares>> RandomElementsAndIntegers(size_t elements, size_t integers,
                                                              int bits);
  // ceil(log2(number of summands)) of RandomIntegers (0 when integers come from bits).
  int RandomIntegerSlackBits() const;
  // Malicious mode without PRSS: a contributor to an interactive random integer could deal a
  // value far outside [0, 2^bits) and make a masked opening wrap, and no check of sharings sees
  // that. Then RandomIntegers refuses, and the callers (Preprocess, IsNonzeroShared) build each
  // integer from verified random bits instead (sum_i 2^i b_i: Catrina and de Hoogh's PRandInt).
  bool RandomIntegersFromBits() const {
    return options_.security == Security::kMalicious && !use_prss_;
  }

  // Ends the session with an abort blamed on this party (e.g. its own input was invalid), so
  // that peers stop waiting. Returns the agreed abort.
  Status Abort(const Status& reason);

  // Confirmation round that ends the session on every party; frees parked frames.
  Status Finish();

  // The counters so far (prf_bytes and prg_bytes read from the PRFs and the Prg).
  EngineStats stats() const;
  const std::vector<RevealRecord>& reveals() const { return reveals_; }
  // Per-phase accounting: the rounds, frames and bytes from here on count toward `phase`
  // ("set-up" until the first call; the auction names input, start, preprocessing, iterations,
  // outputs). PhaseCosts lists every phase named so far, in first-use order.
  void SetCostPhase(std::string_view phase);
  std::vector<PhaseCost> PhaseCosts() const;
  // The sticky abort, if the session has aborted.
  const std::optional<Status>& aborted() const { return aborted_; }

  // The point of no return of a session's private outputs. Every receiver of an output
  // (OpenToEach, a committee client) reconstructs it from the shares of *all* computing
  // parties, so while one party has not called BeginOutputs no output can exist anywhere. A
  // party whose session fails before it began outputs therefore knows that nobody got one, and
  // the session may be run again (doc/threat-model.md, "Retries"); after, it may not. The
  // auction calls it just before it sends its first output share.
  void BeginOutputs() { outputs_begun_ = true; }
  bool outputs_begun() const { return outputs_begun_; }

 private:
  // One round: send out[j] to every j in send_to, receive `expected[j]` elements from every j in
  // recv_from. result[j] holds what j sent (result[self] = out[self]).
  Result<std::vector<std::vector<Fp>>> Exchange(const std::vector<std::vector<Fp>>& out,
                                                PartySet send_to, PartySet recv_from,
                                                const std::vector<size_t>& expected);
  Result<std::vector<Bytes>> ExchangeBytes(std::vector<Bytes> out, PartySet send_to,
                                           PartySet recv_from);
  Result<std::vector<Fp>> Reconstruct(const std::vector<std::vector<Fp>>& from_all, size_t count);
  // Values of `count` sharings of degree d (t, or N - 1) whose shares are from_all[j][offset + k],
  // checked against every share when check_openings is on.
  Result<std::vector<Fp>> ReconstructAt(const std::vector<std::vector<Fp>>& from_all,
                                        size_t offset, size_t count, int d);
  // FusedRound without the malicious-mode guard (the engine's own rounds). In malicious mode
  // it first checks what an opening needs checked, and a round that reduces products also
  // opens the coin of the next check (CheckedRound). The checks' own rounds are AllToAllRound.
  Result<FusedResult> Round(const Shares& local, const Shares& to_open,
                            const Shares& local_to_open);
  Result<FusedResult> RelayRound(const Shares& local, const Shares& to_open,
                                 const Shares& local_to_open);
  Result<FusedResult> CheckedRound(const Shares& local, const Shares& to_open,
                                   const Shares& local_to_open);
  // Malicious mode: checks the products and inputs the last coin covers (those recorded before
  // the latest round that reduced products), two rounds; a no-op when it covers nothing.
  Status CheckCovered(std::string_view phase);
  bool HasUncovered() const {
    return check_z_.size() > covered_z_ || check_dealt_.size() > covered_dealt_ ||
           !check_king_.empty() || !check_open_x_.empty();
  }
  // Malicious mode: refuses a round whose products the engine cannot verify.
  Status CheckVerifiable(const Shares& local, const Shares& local_to_open, const char* what) const;
  // Malicious mode: records products z_k = x_k * y_k for Verify, with [r x_k] and [y_k].
  void RecordProducts(const Shares& rx, const Shares& y, const Shares& z);
  // ... and sums z_o = sum of x_k y_k over the terms k with out[k] = o.
  void RecordSums(const Shares& rx, const std::vector<uint32_t>& factor_of, const Shares& y,
                  const std::vector<uint32_t>& out, const Shares& z);
  void RecordDealt(const Shares& dealt);
  void RecordResharedIfNeeded(const Shares& products);
  Status VerifyIfPending(std::string_view phase);
  // TestCheat: whether this round of `phase` is the one to cheat in (counts the rounds).
  bool CheatNow(CheatPhase phase);
  // Adds the cheat's delta to v[element mod size] (nothing when v is empty).
  void ApplyCheat(std::vector<Fp>& v, size_t offset, size_t count);
  // For TestCheat, about the next Round: the phase of its products and of its openings, and
  // how many of its local values are products (the rest are their MACs; 0: all).
  CheatPhase product_phase_ = CheatPhase::kMul;
  CheatPhase open_phase_ = CheatPhase::kOpen;
  size_t product_count_ = 0;
  Status IntegrityFailure(std::string_view what);
  Result<FusedResult> AllToAllRound(const Shares& local, const Shares& to_open,
                                    const Shares& local_to_open);
  Result<FusedResult> KingRound(const Shares& local, const Shares& to_open,
                                const Shares& local_to_open);
  // This party's reshares of `local` (one vector per party), when it is one of the 2t + 1
  // resharers; and the reduced shares from what resharers sent (in[j][offset ..]).
  std::vector<std::vector<Fp>> ReshareOut(const Shares& local);
  Shares ReshareCombine(const std::vector<std::vector<Fp>>& in, size_t count);
  // `count` sharings of zero of degree N - 1 from the pairwise keys: no communication.
  Shares ZeroSharings(size_t count);
  // PRSS random sharings of degree t.
  Shares PrssRandom(size_t count);
  // Output k of batch b: sum_i beta_i^k dealt[i][b] (beta_i = i + 1, k < N - t).
  Shares VandermondeExtract(const std::vector<std::vector<Fp>>& dealt, size_t count) const;
  // This party's seeded shares from `dealer` for `count` counters from `counter` (its
  // pairwise key's PRF), or, as dealer, the shares of its peer at position k.
  Shares SeededFrom(int dealer, uint64_t counter, size_t count) const;
  Shares SeededTo(int peer, uint64_t counter, size_t count) const;
  Result<std::pair<Shares, Shares>> InteractiveElementsAndIntegers(size_t elements,
                                                                   size_t integers, int bits,
                                                                   bool cheat = false);
  // Interactive random sharings in two halves, so that a dealing can ride on another round
  // (malicious mode: the next check's coin and fresh values ride on the round that opens the
  // current coin). DealOut draws this party's dealing (frames in out, to send_to; expected[j]
  // elements from each j in recv_from); DealIn extracts the sharings from what arrived.
  struct Dealing {
    uint64_t counter = 0;
    size_t elements = 0, integers = 0, B = 0;
    std::vector<std::vector<Fp>> out;
    std::vector<Fp> dealt_me;
    PartySet send_to = 0, recv_from = 0;
    std::vector<size_t> expected;
  };
  Dealing DealOut(size_t elements, size_t integers, int bits, bool cheat);
  std::pair<Shares, Shares> DealIn(Dealing& d, std::vector<std::vector<Fp>>& in);
  void WipeDealing(Dealing& d);
  // Turns a failure into the session's agreed abort (see the header comment). `culprit` is a
  // transport index (Culprit maps a party), or -1.
  Status Fail(const Status& local, int culprit);
  int Culprit(int party) const;
  // The committee names distinct endpoints and includes this one.
  Status CheckParties() const;
  // Set-up's PRSS part: the key frames this party deals (keys it keeps go to `keys`; how many
  // keys each peer deals to it to `expected_from`), and the check of one received frame.
  std::vector<Bytes> PrssKeyFrames(std::map<PartySet, Prg::Seed>* keys,
                                   std::vector<size_t>* expected_from);
  Status ParsePrssKeys(int from, const Bytes& frame, size_t count,
                       std::map<PartySet, Prg::Seed>* keys);

  const Shamir& shamir_;
  Transport& transport_;
  Prg& rng_;
  uint64_t prg_base_ = 0;  // rng_.bytes_drawn() when the engine was made
  EngineOptions options_;
  std::vector<int> endpoints_;  // transport index of each party
  int self_ = -1;
  bool use_prss_ = false;
  bool setup_done_ = false;
  std::optional<Prss> prss_;
  uint64_t prss_counter_ = 0;
  // Interactive randomness: PRFs of the pairwise keys (deal_to_[j]: this party deals to j;
  // deal_from_[j]: j deals to it), the next unused counter (the same on every party), and this
  // party's seeded-sharing maps as a dealer.
  std::vector<std::optional<Prf>> deal_to_, deal_from_;
  uint64_t deal_counter_ = 0;
  std::optional<SeededSharingMap> deal_t_random_, deal_t_given_;
  Fp zero_scale_{};  // 1 / lambda_self: the Lagrange weight at 0 over all N points, inverted
  uint64_t king_rotation_ = 0;  // the king of element g of the next king round: (g + this) mod N
  uint64_t step_ = 0;
  EngineStats stats_;
  std::vector<RevealRecord> reveals_;
  std::vector<PhaseCost> phase_costs_{PhaseCost{"set-up"}};  // the last one is current
  size_t cost_phase_ = 0;
  EngineStats cost_phase_start_;
  // Malicious security: this party's share of the key [r] and the pending checks: output o
  // contributes r * z_o, term k contributes -(r x_k) * y_k to output check_out_[k]; the dealt
  // input shares to degree-check; the phase name.
  Fp mac_key_{};
  // Without PRSS, the check's randomness comes from interactive sharings: the next check's
  // coin and its two fresh values (the inputs' mask, the zero test's factor), dealt at set-up
  // and then on the round that opens each coin (riding_deal_), so that both fresh values were
  // fixed before their coin was opened; check_fresh_: the two of the latest coin.
  Shares check_next_random_, check_fresh_;
  std::optional<Dealing> riding_deal_;
  // This party's share of the next check's coin (PRSS, or the interactive triple above, whose
  // successor then rides on the coin's round).
  Fp NextCoinShare();
  Status SetupInteractiveChecks();
  Shares check_rx_, check_y_, check_z_, check_dealt_;
  std::vector<size_t> check_out_;
  // The king relay: every value this party got in a second hop (its parties must have got the
  // same), and each degree-t opening made through a king with this party's share of it.
  Shares check_king_, check_open_x_, check_open_v_;
  // Entries were recorded before the latest round that reduced products: an opening must check
  // them first (CheckedRound).
  bool older_pending_ = false;
  // The coin opened in the latest round that reduced products, and how many of the pending
  // outputs, terms and dealt shares it covers (all recorded before that round).
  Fp coin_{};
  size_t covered_z_ = 0, covered_rx_ = 0, covered_dealt_ = 0;
  std::string context_, phase_;
  uint64_t cheat_seen_ = 0;  // rounds of options_.test_cheat.phase so far
  std::optional<Status> aborted_;
  bool outputs_begun_ = false;
};

}  // namespace privauction
