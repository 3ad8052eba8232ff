// Malicious security for the engine (Security::kMalicious): the product and input checks.
//
// The construction is Chida, Genkin, Hamada, Ikarashi, Kikuchi, Lindell and Nof, "Fast
// Large-Scale Honest-Majority MPC for Malicious Adversaries" (CRYPTO 2018), Protocol 3.x, with
// one change: instead of carrying [r x] along every wire, the round that makes a product
// [x y] also reduces [r x] for its left factor, so the protocols above the engine keep working
// on plain shares. DN07 degree reduction is secure up to additive attacks (Genkin et al., STOC
// 2014): a deviating party can only make [z] = [x y + d] and [r x + e] for errors d, e of its
// choice, fixed before it sees the coin below. Verify tests
//
//     T = sum_k rho^(k+1) ((r x_k) y_k - r z_k) = sum_k rho^(k+1) (e_k y_k - r d_k) = 0
//
// with rho a public coin drawn after the products. If some d_k != 0 the sum has the term
// -r sum_k rho^(k+1) d_k, nonzero except with probability K / p over rho, and r is uniform and
// unknown to the adversary, so T = 0 with probability at most (K + 1) / p (p = 2^127 - 1).
// T is zero-tested without opening it or r: [T] is reduced, and s T is opened for a fresh
// random [s] (0 when T = 0, uniform otherwise). Dealt inputs are checked by opening
// [mu] + sum_i rho^i [v_i] for a fresh random [mu] against all N shares: an input whose honest
// shares are not on one degree-t polynomial makes the opened shares inconsistent except with
// probability about 1 / p. Openings are checked against all N shares (N >= 2t + 1: the N - t
// honest shares fix the polynomial), so every opened value is right or the session aborts.
// When the checks run: CheckedRound below, and the callers of Verify (engine.cc, auction.cc,
// preprocessing.cc).
#include <string>
#include <utility>

#include "privauction/engine.h"

namespace privauction {

Status Engine::CheckVerifiable(const Shares& local, const Shares& local_to_open,
                               const char* what) const {
  if (options_.security != Security::kMalicious) return Status::Ok();
  if (local.empty() && local_to_open.empty()) return Status::Ok();
  return Status::FailedPrecondition(
      std::string(what) +
      " of local products cannot be verified in malicious mode: use Mul, MulAndOpenMasked or "
      "OpenProducts");
}

void Engine::RecordProducts(const Shares& rx, const Shares& y, const Shares& z) {
  const size_t base = check_z_.size();
  for (size_t k = 0; k < z.size(); ++k) check_out_.push_back(base + k);
  check_rx_.insert(check_rx_.end(), rx.begin(), rx.end());
  check_y_.insert(check_y_.end(), y.begin(), y.end());
  check_z_.insert(check_z_.end(), z.begin(), z.end());
}

// Each term gets its factor's [r a] (check_rx_ holds one per term, so the check below needs
// no factor table).
void Engine::RecordSums(const Shares& rx, const std::vector<uint32_t>& factor_of, const Shares& y,
                        const std::vector<uint32_t>& out, const Shares& z) {
  const size_t base = check_z_.size();
  for (uint32_t o : out) check_out_.push_back(base + o);
  check_rx_.reserve(check_rx_.size() + factor_of.size());
  for (uint32_t a : factor_of) check_rx_.push_back(rx[a]);
  check_y_.insert(check_y_.end(), y.begin(), y.end());
  check_z_.insert(check_z_.end(), z.begin(), z.end());
}

Result<Engine::FusedResult> Engine::ReduceSums(const ProductSums& sums, const Shares& to_open) {
  const bool verify = options_.security == Security::kMalicious;
  if (verify != sums.keep_terms_) {
    return Status::InvalidArgument("ReduceSums: the sums were not made by this engine's Sums");
  }
  const Field& f = field();
  const size_t P = sums.outputs(), F = sums.factors();
  Shares local = sums.local_;
  if (verify) {
    local.reserve(P + F);
    for (const Fp& a : sums.a_) local.push_back(f.Mul(mac_key_, a));
  }
  product_phase_ = CheatPhase::kReshare;
  product_count_ = P;
  PA_ASSIGN_OR_RETURN(FusedResult r, Round(local, to_open, {}));
  if (verify) {
    const Shares ra(r.products.begin() + static_cast<std::ptrdiff_t>(P), r.products.end());
    r.products.resize(P);
    RecordSums(ra, sums.factor_of_, sums.b_, sums.out_, r.products);
    if (pending_checks() > kMaxPendingChecks) PA_RETURN_IF_ERROR(Verify(phase_));
  }
  return r;
}

void Engine::RecordDealt(const Shares& dealt) {
  if (options_.security != Security::kMalicious) return;
  check_dealt_.insert(check_dealt_.end(), dealt.begin(), dealt.end());
}

namespace {
constexpr std::pair<CheatPhase, const char*> kCheatPhaseNames[] = {
    {CheatPhase::kInput, "input"}, {CheatPhase::kMul, "mul"},   {CheatPhase::kReshare, "reshare"},
    {CheatPhase::kOpen, "open"},   {CheatPhase::kBits, "bits"}, {CheatPhase::kOutput, "output"},
    {CheatPhase::kKing, "king"},   {CheatPhase::kMatch, "match"}};
}  // namespace

const char* CheatPhaseName(CheatPhase phase) {
  for (const auto& [p, name] : kCheatPhaseNames) {
    if (p == phase) return name;
  }
  return "none";
}

std::optional<CheatPhase> CheatPhaseFromName(std::string_view name) {
  for (const auto& [p, n] : kCheatPhaseNames) {
    if (name == n) return p;
  }
  return std::nullopt;
}

// The agreed abort carries the cause only (every party's text is the same); `what` is for
// this party's debugging.
bool Engine::CheatNow(CheatPhase phase) {
  const TestCheat& c = options_.test_cheat;
  if (c.phase == CheatPhase::kNone || c.phase != phase) return false;
  return cheat_seen_++ == c.occurrence;
}

void Engine::ApplyCheat(std::vector<Fp>& v, size_t offset, size_t count) {
  if (count == 0) return;
  Fp& x = v[offset + options_.test_cheat.element % count];
  x = field().Add(x, field().FromU128(options_.test_cheat.delta));
  stats_.test_cheats = 1;
}

Status Engine::IntegrityFailure(std::string_view what) {
  return Fail(Status::Integrity(std::string(what)), -1);
}

Status Engine::VerifyIfPending(std::string_view phase) {
  if (options_.security != Security::kMalicious || pending_checks() == 0) return Status::Ok();
  return Verify(std::string("the reveal of ") + std::string(phase));
}

// Malicious mode, outside Verify's own rounds. Before a round that opens anything (masked
// values, degree-2t values), the products recorded before the latest product round are
// checked: an error in those may have been multiplied by a secret since (d * w), and a
// statistically masked opening of a value carrying d * w would show w. The latest product
// round's own errors are constants the deviating party chose, so opening a value they touch
// shows it nothing it did not know; they are checked at the next opening after another product
// round, or by Verify. A round that reduces products also opens a fresh coin for that check,
// covering everything recorded before it: the errors it covers were fixed before the coin was
// drawn.
Result<Engine::FusedResult> Engine::CheckedRound(const Shares& local, const Shares& to_open,
                                                 const Shares& local_to_open) {
  if ((!to_open.empty() || !local_to_open.empty()) && older_pending_) {
    // With the king relay no coin rode on the product rounds: Verify opens one.
    PA_RETURN_IF_ERROR(options_.relay == Relay::kKing
                           ? Verify("the check before a masked opening")
                           : CheckCovered("the check before a masked opening"));
  }
  if (local.empty()) return RelayRound(local, to_open, local_to_open);
  older_pending_ = pending_checks() > 0;
  // The coin must reach every party from every party (a king could pick it), so it rides on
  // all-to-all rounds only.
  if (options_.relay == Relay::kKing || !HasUncovered()) {
    PA_ASSIGN_OR_RETURN(FusedResult r, RelayRound(local, to_open, local_to_open));
    RecordResharedIfNeeded(r.products);
    return r;
  }
  if (!use_prss_ && check_next_random_.size() != 3) {
    return Fail(Status::Internal("the next check's randomness was not dealt"), -1);
  }
  Shares open = to_open;
  open.push_back(NextCoinShare());
  ++stats_.random_elements;
  const size_t z = check_z_.size(), rx = check_rx_.size(), dealt = check_dealt_.size();
  PA_ASSIGN_OR_RETURN(FusedResult r, RelayRound(local, open, local_to_open));
  coin_ = r.opened.back();
  r.opened.pop_back();
  covered_z_ = z;
  covered_rx_ = rx;
  covered_dealt_ = dealt;
  RecordResharedIfNeeded(r.products);
  return r;
}

// All-to-all with N > 2t + 1 (an even number of parties, or a committee of that size): the
// N - t honest parties hold more shares than a degree-t polynomial needs, so a resharer that
// deals off its polynomial would leave them an inconsistent sharing, which is not a product
// with an additive error (the form the check above is sound for). The reduced sharings are
// therefore checked like dealt inputs (Lindell and Nof, CCS 2017: every sharing a party deals
// is verified to be of degree t). With N = 2t + 1 any t + 1 honest shares are consistent, and
// through a king the products are v - [r]_t for a public v and a consistent [r]_t.
void Engine::RecordResharedIfNeeded(const Shares& products) {
  if (options_.relay == Relay::kKing || parties() <= 2 * threshold() + 1) return;
  RecordDealt(products);
}

Status Engine::Verify(std::string_view phase) {
  if (aborted_) return *aborted_;
  if (options_.security != Security::kMalicious || pending_checks() == 0) return Status::Ok();
  if (!setup_done_) return Status::FailedPrecondition("Verify before Setup");
  if (HasUncovered()) {
    // A coin of its own, drawn after everything pending was made.
    phase_ = context_.empty() ? std::string(phase) : context_ + ", " + std::string(phase);
    if (!use_prss_ && check_next_random_.size() != 3) {
      return Fail(Status::Internal("the next check's randomness was not dealt"), -1);
    }
    Result<FusedResult> coin = AllToAllRound({}, Shares{NextCoinShare()}, {});
    ++stats_.random_elements;
    if (!coin.ok()) return coin.status();
    coin_ = coin->opened[0];
    covered_z_ = check_z_.size();
    covered_rx_ = check_rx_.size();
    covered_dealt_ = check_dealt_.size();
  }
  return CheckCovered(phase);
}

namespace {

// Drops the first `count` elements of v, wiped.
void DropFront(Shares& v, size_t count) {
  SecureWipe(v.data(), count * sizeof(Fp));
  v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(count));
}

}  // namespace

// The check of the covered prefix of the pending products and inputs, with coin_ as rho, and
// (king relay, where every check has a coin of its own) of everything the kings sent back.
// Round 1: reduce T; open the masked combination of the dealt inputs, the combination
// E = sum_j w_j ([x_j] - v_j) of the openings made through kings (0 when every king sent the
// value its shares give), and each party's D = sum_j w_j v_j over the values kings sent it,
// as a constant sharing (every share the same when every party got the same values). Output
// o has weight rho^(o+1): T = sum_o rho^(o+1) (sum of its terms' (r x_k) y_k - r z_o).
// Round 2: the zero test of s T. Both rounds are all-to-all, whatever the relay.
Status Engine::CheckCovered(std::string_view phase) {
  if (aborted_) return *aborted_;
  const size_t products = covered_z_, terms = covered_rx_, inputs = covered_dealt_;
  const size_t kings = check_king_.size(), opens = check_open_x_.size();
  if (products == 0 && inputs == 0 && kings == 0) return Status::Ok();
  phase_ = context_.empty() ? std::string(phase) : context_ + ", " + std::string(phase);
  const Field& f = field();
  // The inputs' mask and the zero test's factor: PRSS, or the two dealt with the coin (before
  // it was opened, so that a dealer's error in the mask was fixed before rho was known).
  Shares fresh;
  if (use_prss_) {
    fresh = PrssRandom(2);
  } else if (check_fresh_.size() == 2) {
    fresh = std::move(check_fresh_);
    check_fresh_.clear();
  } else {
    return Fail(Status::Internal("a check without its coin's fresh values"), -1);
  }
  stats_.random_elements += 2;
  const Fp rho = coin_;
  Fp weight = f.One(), t_local = f.Zero(), dealt = fresh[0], e = f.Zero(), d = f.Zero();
  Shares alpha(products);
  for (size_t o = 0; o < products; ++o) {
    weight = f.Mul(weight, rho);
    alpha[o] = weight;
    t_local = f.Sub(t_local, f.Mul(weight, f.Mul(mac_key_, check_z_[o])));
  }
  for (size_t k = 0; k < terms; ++k) {
    t_local = f.Add(t_local, f.Mul(alpha[check_out_[k]], f.Mul(check_rx_[k], check_y_[k])));
  }
  for (size_t i = 0; i < inputs; ++i) {
    weight = f.Mul(weight, rho);
    dealt = f.Add(dealt, f.Mul(weight, check_dealt_[i]));
  }
  for (size_t j = 0; j < opens; ++j) {
    weight = f.Mul(weight, rho);
    e = f.Add(e, f.Mul(weight, f.Sub(check_open_x_[j], check_open_v_[j])));
  }
  for (size_t j = 0; j < kings; ++j) {
    weight = f.Mul(weight, rho);
    d = f.Add(d, f.Mul(weight, check_king_[j]));
  }
  // Drop what is checked; the later entries' outputs move down by `products`.
  DropFront(check_z_, products);
  DropFront(check_rx_, terms);
  DropFront(check_y_, terms);
  DropFront(check_dealt_, inputs);
  DropFront(alpha, alpha.size());
  DropFront(check_king_, kings);
  DropFront(check_open_x_, opens);
  DropFront(check_open_v_, opens);
  check_out_.erase(check_out_.begin(), check_out_.begin() + static_cast<std::ptrdiff_t>(terms));
  for (size_t& o : check_out_) o -= products;
  covered_z_ = covered_rx_ = covered_dealt_ = 0;
  older_pending_ = false;
  Shares to_open;
  if (inputs > 0) to_open.push_back(dealt);
  if (opens > 0) to_open.push_back(e);
  if (kings > 0) to_open.push_back(d);
  PA_ASSIGN_OR_RETURN(FusedResult reduced,
                      AllToAllRound(products > 0 ? Shares{t_local} : Shares{}, to_open, {}));
  // (An inconsistent opening fails inside the round, naming the phase: a dealt input off its
  // polynomial, or parties that got different values from a king.)
  if (opens > 0 && !(reduced.opened[inputs > 0 ? 1 : 0] == f.Zero())) {
    return IntegrityFailure("a king sent back a value its shares do not give");
  }
  if (kings > 0 && !(reduced.opened.back() == d)) {
    return IntegrityFailure("a king sent different values to different parties");
  }
  if (products > 0) {
    PA_ASSIGN_OR_RETURN(FusedResult zero,
                        AllToAllRound({}, {}, Shares{f.Mul(fresh[1], reduced.products[0])}));
    if (!(zero.opened_products[0] == f.Zero())) {
      return IntegrityFailure("a product or its reshare was altered");
    }
  }
  phase_ = context_;
  ++stats_.verifications;
  stats_.verified_products += products;
  stats_.verified_inputs += inputs;
  return Status::Ok();
}

}  // namespace privauction
