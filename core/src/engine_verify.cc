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
#include <string>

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

void Engine::RecordSums(const Shares& rx, const Shares& y, const std::vector<uint32_t>& out,
                        const Shares& z) {
  const size_t base = check_z_.size();
  for (uint32_t o : out) check_out_.push_back(base + o);
  check_rx_.insert(check_rx_.end(), rx.begin(), rx.end());
  check_y_.insert(check_y_.end(), y.begin(), y.end());
  check_z_.insert(check_z_.end(), z.begin(), z.end());
}

Result<Engine::FusedResult> Engine::ReduceSums(const ProductSums& sums, const Shares& to_open) {
  const bool verify = options_.security == Security::kMalicious;
  if (verify != sums.keep_terms_) {
    return Status::InvalidArgument("ReduceSums: the sums were not made by this engine's Sums");
  }
  const Field& f = field();
  const size_t P = sums.outputs(), K = sums.terms();
  Shares local = sums.local_;
  if (verify) {
    local.reserve(P + K);
    for (const Fp& a : sums.a_) local.push_back(f.Mul(mac_key_, a));
  }
  product_phase_ = CheatPhase::kReshare;
  product_count_ = P;
  PA_ASSIGN_OR_RETURN(FusedResult r, Round(local, to_open, {}));
  if (verify) {
    const Shares ra(r.products.begin() + static_cast<std::ptrdiff_t>(P), r.products.end());
    r.products.resize(P);
    RecordSums(ra, sums.b_, sums.out_, r.products);
    if (pending_checks() > kMaxPendingChecks) PA_RETURN_IF_ERROR(Verify(phase_));
  }
  return r;
}

void Engine::RecordDealt(const Shares& dealt) {
  if (options_.security != Security::kMalicious) return;
  check_dealt_.insert(check_dealt_.end(), dealt.begin(), dealt.end());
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

Status Engine::Verify(std::string_view phase) {
  if (aborted_) return *aborted_;
  if (options_.security != Security::kMalicious || pending_checks() == 0) return Status::Ok();
  if (!setup_done_) return Status::FailedPrecondition("Verify before Setup");
  phase_ = context_.empty() ? std::string(phase) : context_ + ", " + std::string(phase);
  const Field& f = field();
  const Shares fresh = PrssRandom(3);  // the coin, the inputs' mask, the zero test's factor
  stats_.random_elements += 3;

  // Round 1: the public coin.
  PA_ASSIGN_OR_RETURN(FusedResult coin, Round({}, {fresh[0]}, {}));
  const Fp rho = coin.opened[0];

  // Round 2: reduce T; open the masked combination of the dealt inputs. Output o has weight
  // rho^(o+1): T = sum_o rho^(o+1) (sum of its terms' (r x_k) y_k - r z_o).
  Fp weight = f.One(), t_local = f.Zero(), dealt = fresh[1];
  Shares alpha(check_z_.size());
  for (size_t o = 0; o < check_z_.size(); ++o) {
    weight = f.Mul(weight, rho);
    alpha[o] = weight;
    t_local = f.Sub(t_local, f.Mul(weight, f.Mul(mac_key_, check_z_[o])));
  }
  for (size_t k = 0; k < check_rx_.size(); ++k) {
    t_local = f.Add(t_local, f.Mul(alpha[check_out_[k]], f.Mul(check_rx_[k], check_y_[k])));
  }
  for (const Fp& v : check_dealt_) {
    weight = f.Mul(weight, rho);
    dealt = f.Add(dealt, f.Mul(weight, v));
  }
  const size_t products = check_z_.size(), inputs = check_dealt_.size();
  for (Shares* v : {&check_rx_, &check_y_, &check_z_, &check_dealt_, &alpha}) {
    SecureWipe(v->data(), v->size() * sizeof(Fp));
    v->clear();
  }
  check_out_.clear();
  PA_ASSIGN_OR_RETURN(FusedResult reduced,
                      Round(products > 0 ? Shares{t_local} : Shares{},
                            inputs > 0 ? Shares{dealt} : Shares{}, {}));
  // (An inconsistent opening of the inputs' combination fails inside Round, naming the phase.)

  // Round 3: the zero test of T.
  if (products > 0) {
    const Shares st{f.Mul(fresh[2], reduced.products[0])};
    PA_ASSIGN_OR_RETURN(FusedResult zero, Round({}, {}, st));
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
