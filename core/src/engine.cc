#include "privauction/engine.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <map>
#include <thread>
#include <tuple>

#include "privauction/abort_agreement.h"
#include "privauction/wire.h"

namespace privauction {

namespace {

PartySet Bit(int i) { return PartySet{1} << i; }

PartySet FirstParties(int k) { return AllParties(k); }

}  // namespace

Shares AddShares(const Field& f, const Shares& a, const Shares& b) {
  assert(a.size() == b.size());
  Shares out(a.size());
  for (size_t k = 0; k < a.size(); ++k) out[k] = f.Add(a[k], b[k]);
  return out;
}

Engine::Engine(const Shamir& shamir, Transport& transport, Prg& rng, EngineOptions options)
    : shamir_(shamir),
      transport_(transport),
      rng_(rng),
      prg_base_(rng.bytes_drawn()),
      options_(std::move(options)) {
  use_prss_ = WouldUsePrss(options_, shamir_.parties(), shamir_.threshold());
  endpoints_ = options_.committee;
  if (endpoints_.empty()) {
    for (int j = 0; j < transport_.parties(); ++j) endpoints_.push_back(j);
  }
  const auto it = std::find(endpoints_.begin(), endpoints_.end(), transport_.self());
  if (it != endpoints_.end()) self_ = static_cast<int>(it - endpoints_.begin());
}

Status Engine::CheckParties() const {
  const int n = transport_.parties();
  if (static_cast<int>(endpoints_.size()) != shamir_.parties()) {
    return Status::InvalidArgument("the engine has " + std::to_string(shamir_.parties()) +
                                   " parties but " + std::to_string(endpoints_.size()) +
                                   " endpoints were named");
  }
  for (size_t k = 0; k < endpoints_.size(); ++k) {
    if (endpoints_[k] < 0 || endpoints_[k] >= n || (k > 0 && endpoints_[k] <= endpoints_[k - 1])) {
      return Status::InvalidArgument(
          "committee endpoints must be distinct transport indices in ascending order");
    }
  }
  if (self_ < 0) {
    return Status::InvalidArgument("endpoint " + std::to_string(transport_.self()) +
                                   " is not a committee member");
  }
  return Status::Ok();
}

bool Engine::WouldUsePrss(const EngineOptions& options, int parties, int t) {
  switch (options.randomness) {
    case RandomnessMode::kPrss: return true;
    case RandomnessMode::kInteractive: return false;
    case RandomnessMode::kAuto: break;
  }
  return Prss::CoalitionCount(parties - 1, t) <= options.prss_max_keys;
}

Engine::~Engine() = default;

EngineStats Engine::stats() const {
  EngineStats s = stats_;
  s.prf_bytes = prss_ ? prss_->prf_bytes() : 0;
  for (const auto* prfs : {&deal_to_, &deal_from_}) {
    for (const std::optional<Prf>& p : *prfs) {
      if (p) s.prf_bytes += p->output_bytes();
    }
  }
  s.prg_bytes = rng_.bytes_drawn() - prg_base_;
  s.test_cheat_rounds = cheat_seen_;
  return s;
}

namespace {
void AddCost(PhaseCost& c, const EngineStats& now, const EngineStats& start) {
  c.rounds += now.rounds - start.rounds;
  c.messages_sent += now.messages_sent - start.messages_sent;
  c.bytes_sent += now.bytes_sent - start.bytes_sent;
}
}  // namespace

void Engine::SetCostPhase(std::string_view phase) {
  if (phase_costs_[cost_phase_].phase == phase) return;
  AddCost(phase_costs_[cost_phase_], stats_, cost_phase_start_);
  cost_phase_start_ = stats_;
  for (cost_phase_ = 0; cost_phase_ < phase_costs_.size(); ++cost_phase_) {
    if (phase_costs_[cost_phase_].phase == phase) return;
  }
  phase_costs_.push_back(PhaseCost{std::string(phase)});
}

std::vector<PhaseCost> Engine::PhaseCosts() const {
  std::vector<PhaseCost> out = phase_costs_;
  AddCost(out[cost_phase_], stats_, cost_phase_start_);
  return out;
}

Status Engine::Fail(const Status& local, int culprit) {
  if (aborted_) return *aborted_;
  AbortInfo mine;
  if (local.abort_info()) {
    mine = *local.abort_info();  // another party's abort, adopted
  } else {
    mine.session = options_.session;
    mine.step = step_;
    mine.culprit = culprit;  // a transport index (engine parties are mapped by Culprit)
    mine.cause = local.code();
    mine.reporter = transport_.self();
  }
  // Every aborting party announces its view, and announces again whenever it learns of an
  // earlier abort, so that the least one floods to every party even when the link between two
  // parties is the thing that failed (abort_agreement.h).
  std::vector<int> peers;
  for (int j = 0; j < parties(); ++j) {
    if (j != self()) peers.push_back(endpoints_[j]);
  }
  const AbortInfo agreed = AgreeAbort(transport_, mine, peers, options_.abort_grace);
  transport_.EndSession(options_.session);
  const bool integrity_here = agreed.cause == StatusCode::kIntegrity && agreed.step == step_;
  aborted_ = Status::Aborted(agreed, integrity_here ? std::string_view(phase_) : std::string_view());
  return *aborted_;
}

int Engine::Culprit(int party) const { return party < 0 ? -1 : endpoints_[party]; }

Result<std::vector<Bytes>> Engine::ExchangeBytes(std::vector<Bytes> out, PartySet send_to,
                                                 PartySet recv_from) {
  if (aborted_) return *aborted_;
  const int n = parties(), me = self();
  ++step_;
  ++stats_.rounds;
  for (int j = 0; j < n; ++j) {
    if (j == me || !(send_to & Bit(j))) continue;
    stats_.bytes_sent += out[j].size();
    ++stats_.messages_sent;
    Status s = transport_.Send(endpoints_[j], options_.session, step_, std::move(out[j]));
    if (!s.ok()) return Fail(s, Culprit(j));
  }
  std::vector<Bytes> in(n);
  const auto deadline = Clock::now() + options_.receive_timeout;
  for (int j = 0; j < n; ++j) {
    if (j == me || !(recv_from & Bit(j))) continue;
    Result<Bytes> r = transport_.Receive(endpoints_[j], options_.session, step_, deadline);
    if (!r.ok()) return Fail(r.status(), Culprit(j));
    stats_.bytes_received += r->size();
    ++stats_.messages_received;
    in[j] = std::move(r).value();
  }
  return in;
}

Result<std::vector<std::vector<Fp>>> Engine::Exchange(const std::vector<std::vector<Fp>>& out,
                                                      PartySet send_to, PartySet recv_from,
                                                      const std::vector<size_t>& expected) {
  const int n = parties(), me = self();
  std::vector<Bytes> encoded(n);
  for (int j = 0; j < n; ++j) {
    if (j != me && (send_to & Bit(j))) encoded[j] = EncodeElements(field(), out[j]);
  }
  PA_ASSIGN_OR_RETURN(std::vector<Bytes> in, ExchangeBytes(std::move(encoded), send_to, recv_from));
  std::vector<std::vector<Fp>> result(n);
  for (int j = 0; j < n; ++j) {
    if (j == me) {
      result[j] = out[j];
    } else if (recv_from & Bit(j)) {
      Result<std::vector<Fp>> d = DecodeElements(field(), in[j], expected[j]);
      if (!d.ok()) return Fail(d.status(), Culprit(j));
      result[j] = std::move(d).value();
    }
  }
  return result;
}

// Set-up, one round. The frame to each peer j holds, when PRSS is used, the PRSS keys this party
// deals to j (for every coalition T, the lowest-indexed party outside T draws r_T and sends it
// to the other parties outside T), then the 16-byte key for seeded dealing from this party to
// j. Keys never leave the links.
Status Engine::Setup() {
  if (setup_done_) return Status::FailedPrecondition("engine set-up already done");
  PA_RETURN_IF_ERROR(CheckParties());
  if (options_.security == Security::kMalicious) {
    if (!options_.check_openings) {
      return Status::InvalidArgument(
          "malicious security needs checked openings (every opening against all N shares)");
    }
  }
  setup_done_ = true;
  const int n = parties(), t = threshold(), me = self();
  std::map<PartySet, Prg::Seed> prss_keys;
  std::vector<size_t> prss_expected(n, 0);
  std::vector<Bytes> out(n);
  if (use_prss_) out = PrssKeyFrames(&prss_keys, &prss_expected);
  deal_to_.clear();
  deal_to_.resize(n);
  deal_from_.clear();
  deal_from_.resize(n);
  for (int j = 0; j < n; ++j) {
    if (j == me) continue;
    Prg::Seed key = rng_.NextKey();
    deal_to_[j].emplace(key, options_.prf);
    out[j].insert(out[j].end(), key.begin(), key.end());
    SecureWipe(key.data(), key.size());
  }
  const PartySet others = AllParties(n) & ~Bit(me);
  // The key frames move into the transport, which wipes what it releases (Transport::Send);
  // `out` is empty after this, so there is nothing left here to wipe.
  auto in = ExchangeBytes(std::move(out), others, others);
  if (!in.ok()) {
    for (auto& [T, key] : prss_keys) SecureWipe(key.data(), key.size());
    return in.status();
  }
  // Every exit from here on wipes the received key frames and the keys gathered so far
  // (Prss::Create wipes the map it is given).
  struct Wiper {
    std::vector<Bytes>& frames;
    std::map<PartySet, Prg::Seed>& keys;
    ~Wiper() {
      for (auto& b : frames) SecureWipe(b.data(), b.size());
      for (auto& [T, key] : keys) SecureWipe(key.data(), key.size());
    }
  } wiper{*in, prss_keys};
  for (int j = 0; j < n; ++j) {
    if (j == me) continue;
    const Bytes& b = (*in)[j];
    Prg::Seed key{};
    if (b.size() != prss_expected[j] * 24 + key.size()) {
      return Fail(Status::DataLoss(use_prss_ ? "PRSS key frame of wrong length"
                                             : "pairwise key frame of wrong length"),
                  Culprit(j));
    }
    if (use_prss_) PA_RETURN_IF_ERROR(ParsePrssKeys(j, b, prss_expected[j], &prss_keys));
    std::copy(b.end() - key.size(), b.end(), key.begin());
    deal_from_[j].emplace(key, options_.prf);
    SecureWipe(key.data(), key.size());
  }
  deal_t_random_ = MakeSeededSharingMap(shamir_, me, t, false);
  deal_t_given_ = MakeSeededSharingMap(shamir_, me, t, true);
  zero_scale_ = field().Inv(shamir_.RecombinationVector()[me]);
  if (!use_prss_) return options_.security == Security::kMalicious ? SetupInteractiveChecks()
                                                                   : Status::Ok();
  Result<Prss> prss = Prss::Create(shamir_, me, std::move(prss_keys), options_.prf);
  prss_keys.clear();  // moved from; Prss::Create wiped its copy
  if (!prss.ok()) return Fail(prss.status(), -1);
  prss_.emplace(std::move(prss).value());
  if (options_.security == Security::kMalicious) {
    // A dealer that sent different PRSS keys to two holders would make every random sharing
    // inconsistent: one checked opening of a random value shows it (the step's round).
    phase_ = "set-up (PRSS keys)";
    PA_ASSIGN_OR_RETURN(FusedResult probe, AllToAllRound({}, PrssRandom(1), {}));
    (void)probe;
    phase_.clear();
    mac_key_ = PrssRandom(1)[0];
  }
  return Status::Ok();
}

// Malicious mode without PRSS, the set-up's second round (in place of the PRSS probe): the
// MAC key [r] and the first check's coin and fresh values, as interactive random sharings. The
// key is recorded as dealt, so the first check also tests that its honest shares lie on one
// degree-t polynomial; the coin is checked when it is opened (against all N shares).
Status Engine::SetupInteractiveChecks() {
  phase_ = "set-up (the check's randomness)";
  PA_ASSIGN_OR_RETURN(auto r, InteractiveElementsAndIntegers(4, 0, 1));
  phase_.clear();
  mac_key_ = r.first[0];
  RecordDealt(Shares{mac_key_});
  check_next_random_.assign(r.first.begin() + 1, r.first.end());
  SecureWipe(r.first.data(), r.first.size() * sizeof(Fp));
  return Status::Ok();
}

Fp Engine::NextCoinShare() {
  if (use_prss_) return PrssRandom(1)[0];
  // The successor triple rides on the round that opens this coin (AllToAllRound).
  const Fp coin = check_next_random_[0];
  SecureWipe(check_fresh_.data(), check_fresh_.size() * sizeof(Fp));
  check_fresh_.assign(check_next_random_.begin() + 1, check_next_random_.end());
  SecureWipe(check_next_random_.data(), check_next_random_.size() * sizeof(Fp));
  check_next_random_.clear();
  riding_deal_.emplace(DealOut(3, 0, 1, false));
  return coin;
}

std::vector<Bytes> Engine::PrssKeyFrames(std::map<PartySet, Prg::Seed>* keys,
                                         std::vector<size_t>* expected_from) {
  const int n = parties(), t = threshold(), me = self();
  std::vector<Bytes> out(n);
  for (PartySet T : Prss::Coalitions(n, t)) {
    if (T & Bit(me)) continue;
    const PartySet holders = AllParties(n) & ~T;
    const int dealer = std::countr_zero(holders);
    if (dealer == me) {
      Prg::Seed key = rng_.NextKey();
      (*keys)[T] = key;
      for (int j : Members(holders)) {
        if (j == me) continue;
        PutU64(out[j], T);
        out[j].insert(out[j].end(), key.begin(), key.end());
      }
      SecureWipe(key.data(), key.size());
    } else {
      ++(*expected_from)[dealer];
    }
  }
  return out;
}

Status Engine::ParsePrssKeys(int from, const Bytes& frame, size_t count,
                             std::map<PartySet, Prg::Seed>* keys) {
  const int n = parties(), t = threshold(), me = self();
  for (size_t k = 0; k < count; ++k) {
    const PartySet T = GetU64(frame.data() + 24 * k);
    const PartySet holders = AllParties(n) & ~T;
    const bool valid = std::popcount(T) == t && (T & AllParties(n)) == T && !(T & Bit(me)) &&
                       std::countr_zero(holders) == from && keys->count(T) == 0;
    if (!valid) return Fail(Status::DataLoss("PRSS key frame names a wrong subset"), Culprit(from));
    std::copy(frame.begin() + 24 * k + 8, frame.begin() + 24 * k + 24, (*keys)[T].begin());
  }
  return Status::Ok();
}

Shares Engine::SeededFrom(int dealer, uint64_t counter, size_t count) const {
  Shares v(count);
  deal_from_[dealer]->ExpandElements(field(), counter, count, v.data());
  return v;
}

Shares Engine::SeededTo(int peer, uint64_t counter, size_t count) const {
  Shares v(count);
  deal_to_[peer]->ExpandElements(field(), counter, count, v.data());
  return v;
}

Result<std::vector<Shares>> Engine::Input(const std::vector<size_t>& counts,
                                          const std::vector<Fp>& mine) {
  const int n = parties(), me = self();
  if (static_cast<int>(counts.size()) != n || mine.size() != counts[me]) {
    return Status::InvalidArgument("input counts do not match the party list");
  }
  std::vector<std::vector<Fp>> out = shamir_.ShareEach(mine, rng_);
  if (!mine.empty() && CheatNow(CheatPhase::kInput)) {
    // To one receiver (the same error to all would only change this party's own input).
    const int v = options_.test_cheat.victim;
    const int victim = v >= 0 && v < n && v != me ? v : (me + 1) % n;
    ApplyCheat(out[victim], 0, mine.size());
  }
  PartySet senders = 0;
  for (int j = 0; j < n; ++j) {
    if (counts[j] > 0) senders |= Bit(j);
  }
  const PartySet send_to = counts[me] > 0 ? AllParties(n) : 0;
  auto in = Exchange(out, send_to, senders, counts);
  if (!in.ok()) return in.status();
  std::vector<Shares> result(n);
  for (int j = 0; j < n; ++j) {
    if (j == me) {
      result[j] = out[me];
    } else if (counts[j] > 0) {
      result[j] = std::move((*in)[j]);
    }
    RecordDealt(result[j]);
  }
  return result;
}

std::vector<std::vector<Fp>> Engine::ReshareOut(const Shares& local) {
  const int n = parties(), t = threshold(), me = self();
  // Any 2t + 1 points fix a degree-2t polynomial: the others send nothing.
  if (local.empty() || me >= 2 * t + 1) return std::vector<std::vector<Fp>>(n);
  return shamir_.ShareEach(local, rng_);
}

Shares Engine::ReshareCombine(const std::vector<std::vector<Fp>>& in, size_t count) {
  const int resharers = 2 * threshold() + 1;
  const Field& f = field();
  const auto weights = shamir_.LagrangeAtZero(FirstParties(resharers));
  Shares products(count, f.Zero());
  for (int j = 0; j < resharers; ++j) {
    const Fp w = (*weights)[j];
    const auto& v = in[j];
    for (size_t k = 0; k < count; ++k) products[k] = f.Add(products[k], f.Mul(w, v[k]));
  }
  return products;
}

// Degree-(N - 1) sharings of zero from the pairwise keys, without communication: with
// F_ij = PRF of the key party i dealt to party j (i < j), at counter c + k,
//   a_i = sum_{j > i} F_ij - sum_{j < i} F_ji   (so sum_i a_i = 0),
// and this party's share is a_i / lambda_i, lambda the Lagrange weights at 0 over all N points,
// so that sum_i lambda_i z_i = 0. To any t parties the honest parties' a_h are uniform subject
// to their sum (every honest pair's key is unknown to them).
Shares Engine::ZeroSharings(size_t count) {
  const Field& f = field();
  const int n = parties(), me = self();
  const uint64_t c = deal_counter_;
  deal_counter_ += count;
  Shares z(count, f.Zero()), v;
  for (int j = 0; j < n; ++j) {
    if (j == me) continue;
    v = j > me ? SeededTo(j, c, count) : SeededFrom(j, c, count);
    if (j > me) {
      for (size_t k = 0; k < count; ++k) z[k] = f.Add(z[k], v[k]);
    } else {
      for (size_t k = 0; k < count; ++k) z[k] = f.Sub(z[k], v[k]);
    }
  }
  SecureWipe(v.data(), v.size() * sizeof(Fp));
  for (Fp& x : z) x = f.Mul(x, zero_scale_);
  return z;
}

Shares Engine::PrssRandom(size_t count) {
  Shares r(count);
  prss_->RandomShares(prss_counter_, count, r.data());
  prss_counter_ += Prss::RandomCounters(count);
  return r;
}

Result<Engine::FusedResult> Engine::FusedRound(const Shares& local, const Shares& to_open,
                                               const Shares& local_to_open) {
  PA_RETURN_IF_ERROR(CheckVerifiable(local, local_to_open, "FusedRound"));
  return Round(local, to_open, local_to_open);
}

Result<Engine::FusedResult> Engine::Round(const Shares& local, const Shares& to_open,
                                          const Shares& local_to_open) {
  if (aborted_) return *aborted_;
  if (options_.security == Security::kMalicious && setup_done_) {
    return CheckedRound(local, to_open, local_to_open);
  }
  return RelayRound(local, to_open, local_to_open);
}

Result<Engine::FusedResult> Engine::RelayRound(const Shares& local, const Shares& to_open,
                                               const Shares& local_to_open) {
  if (options_.relay == Relay::kKing) return KingRound(local, to_open, local_to_open);
  return AllToAllRound(local, to_open, local_to_open);
}

// Message to j: [my reshares of `local` for j (if I reshare)] ++ [my shares of `to_open`] ++
// [my re-randomised shares of `local_to_open`].
Result<Engine::FusedResult> Engine::AllToAllRound(const Shares& local, const Shares& to_open,
                                                  const Shares& local_to_open) {
  const int n = parties(), t = threshold(), me = self();
  const int resharers = 2 * t + 1;
  const bool reshare = !local.empty();
  const size_t opens = to_open.size() + local_to_open.size();
  const bool i_reshare = reshare && me < resharers;
  // TestCheat: the products (kMul, or kReshare as the caller set) and the openings.
  const CheatPhase product_phase = product_phase_;
  product_phase_ = CheatPhase::kMul;
  const CheatPhase open_phase = open_phase_;
  open_phase_ = CheatPhase::kOpen;
  const int victim = options_.test_cheat.victim;
  const bool cheat_products = reshare && i_reshare && CheatNow(product_phase);
  Shares cheated_local;
  if (cheat_products && victim < 0) {
    cheated_local = local;
    ApplyCheat(cheated_local, 0, product_count_ > 0 ? product_count_ : local.size());
  }
  std::vector<std::vector<Fp>> out = ReshareOut(cheated_local.empty() ? local : cheated_local);
  if (cheat_products && victim >= 0 && victim < n && victim != me) {
    ApplyCheat(out[victim], 0, product_count_ > 0 ? product_count_ : local.size());
  }
  product_count_ = 0;
  if (opens > 0) {
    Shares masked = local_to_open;
    if (!masked.empty()) masked = AddShares(field(), ZeroSharings(masked.size()), masked);
    for (auto& v : out) {
      v.insert(v.end(), to_open.begin(), to_open.end());
      v.insert(v.end(), masked.begin(), masked.end());
    }
    const bool cheat_open = !to_open.empty() && CheatNow(open_phase);
    const bool cheat_bits = !local_to_open.empty() && CheatNow(CheatPhase::kBits);
    for (int j = 0; j < n; ++j) {
      if (j == me || (victim >= 0 && j != victim)) continue;
      const size_t base = i_reshare ? local.size() : 0;
      if (cheat_open) ApplyCheat(out[j], base, to_open.size());
      if (cheat_bits) ApplyCheat(out[j], base + to_open.size(), local_to_open.size());
    }
  }
  const PartySet send_to = (i_reshare || opens > 0) ? AllParties(n) : 0;
  const PartySet recv_from = opens > 0 ? AllParties(n) : (reshare ? FirstParties(resharers) : 0);
  std::vector<size_t> expected(n);
  for (int j = 0; j < n; ++j) {
    expected[j] = ((reshare && j < resharers) ? local.size() : 0) + opens;
  }
  // Malicious mode without PRSS: the next check's randomness rides on the round that opens a
  // coin (NextCoinShare), at the end of each frame; such a round sends to and hears from all.
  std::optional<Dealing> deal = std::move(riding_deal_);
  riding_deal_.reset();
  if (deal) {
    for (int j = 0; j < n; ++j) {
      out[j].insert(out[j].end(), deal->out[j].begin(), deal->out[j].end());
      expected[j] += deal->expected[j];
    }
  }
  auto exchanged = Exchange(out, send_to, recv_from, expected);
  for (auto& v : out) SecureWipe(v.data(), v.size() * sizeof(Fp));
  if (!exchanged.ok()) {
    if (deal) WipeDealing(*deal);
    return exchanged.status();
  }
  auto& in = *exchanged;
  if (deal) {
    std::vector<std::vector<Fp>> dealt_in(n);
    for (int j = 0; j < n; ++j) {
      if (j == me || deal->expected[j] == 0) continue;
      const auto tail = in[j].end() - static_cast<std::ptrdiff_t>(deal->expected[j]);
      dealt_in[j].assign(tail, in[j].end());
      SecureWipe(&*tail, deal->expected[j] * sizeof(Fp));
      in[j].erase(tail, in[j].end());
    }
    check_next_random_ = DealIn(*deal, dealt_in).first;
  }
  FusedResult result;
  if (reshare) result.products = ReshareCombine(in, local.size());
  if (opens > 0) {
    std::vector<std::vector<Fp>> opened_parts(n);
    for (int j = 0; j < n; ++j) {
      const size_t skip = (reshare && j < resharers) ? local.size() : 0;
      opened_parts[j].assign(in[j].begin() + skip, in[j].end());
    }
    PA_ASSIGN_OR_RETURN(result.opened, ReconstructAt(opened_parts, 0, to_open.size(), t));
    PA_ASSIGN_OR_RETURN(result.opened_products,
                        ReconstructAt(opened_parts, to_open.size(), local_to_open.size(), n - 1));
  }
  return result;
}

// Hop 1: every party sends to the king of each element its share of it: local products plus
// [r]_2t (= [r]_t + PRZS zero sharing), shares to open, degree-2t values plus a zero sharing.
// Hop 2: each king reconstructs its elements and sends the values to every party. Without PRSS
// the products are reshared in hop 1 instead (as AllToAllRound) and only openings go to kings.
Result<Engine::FusedResult> Engine::KingRound(const Shares& local, const Shares& to_open,
                                              const Shares& local_to_open) {
  const int n = parties(), me = self();
  const size_t P = local.size(), O = to_open.size(), Q = local_to_open.size();
  const size_t total = P + O + Q;
  // Each product is opened as xy + r at degree N - 1: [r]_t (PRSS, or interactive random
  // sharings in a round of their own) plus a zero sharing of degree N - 1; each degree-2t
  // opening adds a zero sharing of degree N - 1. Both zero sharings cost no communication.
  Shares r_t, masked(total);
  if (P > 0) {
    if (use_prss_) {
      r_t = PrssRandom(P);
    } else {
      PA_ASSIGN_OR_RETURN(r_t, Random(P));
    }
  }
  if (P + Q > 0) {
    const Shares z = ZeroSharings(P + Q);
    for (size_t k = 0; k < P; ++k) masked[k] = field().Add(local[k], field().Add(r_t[k], z[k]));
    for (size_t k = 0; k < Q; ++k) masked[P + O + k] = field().Add(local_to_open[k], z[P + k]);
  }
  std::copy(to_open.begin(), to_open.end(), masked.begin() + P);
  // TestCheat (as in AllToAllRound): the products before they are masked, the shares to open,
  // the degree-2t values; and, as king, what it sends back (kKing).
  const CheatPhase product_phase = product_phase_;
  product_phase_ = CheatPhase::kMul;
  const CheatPhase open_phase = open_phase_;
  open_phase_ = CheatPhase::kOpen;
  const size_t cheat_products = product_count_ > 0 ? product_count_ : P;
  product_count_ = 0;
  if (P > 0 && CheatNow(product_phase)) ApplyCheat(masked, 0, cheat_products);
  if (O > 0 && CheatNow(open_phase)) ApplyCheat(masked, P, O);
  if (Q > 0 && CheatNow(CheatPhase::kBits)) ApplyCheat(masked, P + O, Q);
  const uint64_t rotation = king_rotation_;
  king_rotation_ = (king_rotation_ + total) % static_cast<uint64_t>(n);
  auto king = [&](size_t g) { return static_cast<int>((g + rotation) % n); };

  // Hop 1: every share to its element's king.
  std::vector<std::vector<Fp>> out(n);
  std::vector<size_t> mine(n, 0);  // elements each king handles
  for (size_t g = 0; g < total; ++g) ++mine[king(g)];
  for (size_t g = 0; g < total; ++g) out[king(g)].push_back(masked[g]);
  PartySet kings = 0;
  for (int j = 0; j < n; ++j) {
    if (mine[j] > 0) kings |= Bit(j);
  }
  const std::vector<size_t> expected(n, mine[me]);
  PA_ASSIGN_OR_RETURN(auto in, Exchange(out, kings, mine[me] > 0 ? AllParties(n) : 0, expected));
  FusedResult result;
  if (total == 0) return result;

  // As king: my elements, in order, are a run of products, one of openings, one of degree-2t
  // openings.
  size_t my_p = 0, my_o = 0, my_q = 0;
  for (size_t g = 0; g < total; ++g) {
    if (king(g) != me) continue;
    (g < P ? my_p : g < P + O ? my_o : my_q) += 1;
  }
  std::vector<Fp> values;
  if (mine[me] > 0) {
    PA_ASSIGN_OR_RETURN(values, ReconstructAt(in, 0, my_p, n - 1));
    PA_ASSIGN_OR_RETURN(auto vo, ReconstructAt(in, my_p, my_o, threshold()));
    PA_ASSIGN_OR_RETURN(auto vq, ReconstructAt(in, my_p + my_o, my_q, n - 1));
    values.insert(values.end(), vo.begin(), vo.end());
    values.insert(values.end(), vq.begin(), vq.end());
  }

  // Hop 2.
  std::vector<std::vector<Fp>> out2(n, values);
  if (mine[me] > 0 && CheatNow(CheatPhase::kKing)) {
    const int victim = options_.test_cheat.victim;
    for (int j = 0; j < n; ++j) {
      if (j != me && (victim < 0 || j == victim)) ApplyCheat(out2[j], 0, values.size());
    }
  }
  PA_ASSIGN_OR_RETURN(auto from_kings,
                      Exchange(out2, mine[me] > 0 ? AllParties(n) : 0, kings, mine));
  std::vector<size_t> next(n, 0);
  result.products.resize(P);
  result.opened.resize(O);
  result.opened_products.resize(Q);
  const bool verify = options_.security == Security::kMalicious;
  for (size_t g = 0; g < total; ++g) {
    const int k = king(g);
    const Fp v = from_kings[k][next[k]++];
    if (verify) check_king_.push_back(v);
    if (g < P) {
      result.products[g] = field().Sub(v, r_t[g]);
    } else if (g < P + O) {
      result.opened[g - P] = v;
      if (verify) {
        check_open_x_.push_back(to_open[g - P]);
        check_open_v_.push_back(v);
      }
    } else {
      result.opened_products[g - P - O] = v;
    }
  }
  return result;
}

// Damgard-Nielsen (CRYPTO 2007) extraction: every party dealt B random sharings; output k of
// batch b is sum_i beta_i^k s_{i,b} (beta_i = i + 1, k < N - t). Any N - t columns of that
// Vandermonde matrix are invertible, so the N - t outputs of a batch are uniform and
// independent given what any t parties dealt or hold.
Shares Engine::VandermondeExtract(const std::vector<std::vector<Fp>>& dealt,
                                  size_t count) const {
  const Field& f = field();
  const int n = parties();
  const size_t per = static_cast<size_t>(n - threshold());
  // pw[k][i] = beta_i^k
  std::vector<std::vector<Fp>> pw(std::min(per, count), std::vector<Fp>(n, f.One()));
  for (size_t k = 1; k < pw.size(); ++k) {
    for (int i = 0; i < n; ++i) pw[k][i] = f.Mul(pw[k - 1][i], shamir_.Point(i));
  }
  Shares r(count, f.Zero());
  for (size_t g = 0; g < count; ++g) {
    const size_t b = g / per, k = g % per;
    for (int i = 0; i < n; ++i) r[g] = f.Add(r[g], f.Mul(pw[k][i], dealt[i][b]));
  }
  return r;
}

Result<Shares> Engine::Reshare(const Shares& local) {
  PA_RETURN_IF_ERROR(CheckVerifiable(local, {}, "Reshare"));
  PA_ASSIGN_OR_RETURN(FusedResult r, Round(local, {}, {}));
  return std::move(r.products);
}

// Malicious mode: the products' round also reduces [r a_k] (the MAC of each left factor, Chida
// et al.'s [r x] made where it is needed), so Verify can test r * (a_k b_k) = (r a_k) * b_k.
Result<Engine::FusedResult> Engine::MulAndOpenMasked(const Shares& a, const Shares& b,
                                                     const Shares& to_open) {
  if (a.size() != b.size()) return Status::InvalidArgument("Mul: operand sizes differ");
  const Field& f = field();
  const size_t P = a.size();
  const bool verify = options_.security == Security::kMalicious;
  Shares prod(verify ? 2 * P : P);
  for (size_t k = 0; k < P; ++k) prod[k] = f.Mul(a[k], b[k]);
  if (verify) {
    for (size_t k = 0; k < P; ++k) prod[P + k] = f.Mul(mac_key_, a[k]);
  }
  product_count_ = P;
  PA_ASSIGN_OR_RETURN(FusedResult r, Round(prod, to_open, {}));
  if (verify) {
    const Shares rx(r.products.begin() + static_cast<std::ptrdiff_t>(P), r.products.end());
    r.products.resize(P);
    RecordProducts(rx, b, r.products);
    if (pending_checks() > kMaxPendingChecks) PA_RETURN_IF_ERROR(Verify(phase_));
  }
  return r;
}

Result<std::vector<Fp>> Engine::OpenProducts(const Shares& a, const Shares& b) {
  PA_ASSIGN_OR_RETURN(FusedResult r, MulAndOpenProducts({}, {}, a, b));
  return std::move(r.opened_products);
}

// Reduced: [a_k b_k], then (malicious) [r a_k] and [r c_k]; opened: c_k d_k at degree 2t.
Result<Engine::FusedResult> Engine::MulAndOpenProducts(const Shares& a, const Shares& b,
                                                       const Shares& c, const Shares& d) {
  if (a.size() != b.size() || c.size() != d.size()) {
    return Status::InvalidArgument("MulAndOpenProducts: operand sizes differ");
  }
  const Field& f = field();
  const size_t P = a.size(), Q = c.size();
  const bool verify = options_.security == Security::kMalicious;
  Shares local(verify ? 2 * P + Q : P), to_open(Q);
  for (size_t k = 0; k < P; ++k) local[k] = f.Mul(a[k], b[k]);
  for (size_t k = 0; k < Q; ++k) to_open[k] = f.Mul(c[k], d[k]);
  if (verify) {
    for (size_t k = 0; k < P; ++k) local[P + k] = f.Mul(mac_key_, a[k]);
    for (size_t k = 0; k < Q; ++k) local[2 * P + k] = f.Mul(mac_key_, c[k]);
  }
  product_count_ = P;
  PA_ASSIGN_OR_RETURN(FusedResult r, Round(local, {}, to_open));
  if (verify) {
    auto part = [&](size_t from, size_t n) {
      return Shares(r.products.begin() + static_cast<std::ptrdiff_t>(from),
                    r.products.begin() + static_cast<std::ptrdiff_t>(from + n));
    };
    const Shares ra = part(P, P), rc = part(2 * P, Q);
    r.products.resize(P);
    RecordProducts(ra, b, r.products);
    // A public value q is its own sharing (every share q): the check is r q - (r c) d.
    RecordProducts(rc, d, r.opened_products);
    if (pending_checks() > kMaxPendingChecks) PA_RETURN_IF_ERROR(Verify(phase_));
  }
  return r;
}

Result<Shares> Engine::Mul(const Shares& a, const Shares& b) {
  PA_ASSIGN_OR_RETURN(FusedResult r, MulAndOpenMasked(a, b, {}));
  return std::move(r.products);
}

Result<std::vector<Fp>> Engine::Reconstruct(const std::vector<std::vector<Fp>>& from_all,
                                            size_t count) {
  return ReconstructAt(from_all, 0, count, threshold());
}

Result<std::vector<Fp>> Engine::ReconstructAt(const std::vector<std::vector<Fp>>& from_all,
                                              size_t offset, size_t count, int d) {
  const int n = parties();
  const Field& f = field();
  const auto weights = shamir_.LagrangeAtZero(FirstParties(d + 1));
  std::vector<Fp> values(count, f.Zero());
  for (int j = 0; j <= d; ++j) {
    const Fp w = (*weights)[j];
    const Fp* v = from_all[j].data() + offset;
    for (size_t k = 0; k < count; ++k) values[k] = f.Add(values[k], f.Mul(w, v[k]));
  }
  // Degree-t openings are checked against every share; degree N - 1 ones have no redundancy.
  if (options_.check_openings && d == threshold() && n > d + 1) {
    const auto& ext = shamir_.ExtrapolationMatrix();
    for (int i = d + 1; i < n; ++i) {
      const auto& row = ext[i - (d + 1)];
      for (size_t k = 0; k < count; ++k) {
        Fp predicted = f.Zero();
        for (int j = 0; j <= d; ++j) {
          predicted = f.Add(predicted, f.Mul(row[j], from_all[j][offset + k]));
        }
        if (!(predicted == from_all[i][offset + k])) {
          if (options_.security == Security::kMalicious) {
            return IntegrityFailure("the shares of an opened value are not on one degree-t "
                                    "polynomial");
          }
          return Fail(Status::DataLoss("opened shares are inconsistent"), -1);
        }
      }
    }
  }
  return values;
}

Result<std::vector<Fp>> Engine::OpenMasked(const Shares& a) {
  PA_ASSIGN_OR_RETURN(FusedResult r, FusedRound({}, a));
  return std::move(r.opened);
}

Result<std::vector<Fp>> Engine::Open(const Shares& a, std::string_view label) {
  PA_RETURN_IF_ERROR(VerifyIfPending(label));
  std::vector<Fp> v;
  if (options_.security == Security::kMalicious) {
    // Every party checks every share of a reveal itself, whatever the relay: the control flow
    // follows these values, and no king is trusted with them.
    if (aborted_) return *aborted_;
    open_phase_ = CheatPhase::kMatch;
    // An inconsistent share names the reveal ("iteration 7, the reveal of done").
    phase_ = (context_.empty() ? std::string() : context_ + ", ") + "the reveal of " +
             std::string(label);
    Result<FusedResult> r = AllToAllRound({}, a, {});
    phase_ = context_;
    if (!r.ok()) return r.status();
    v = std::move(r->opened);
  } else {
    open_phase_ = CheatPhase::kMatch;
    PA_ASSIGN_OR_RETURN(v, OpenMasked(a));
  }
  reveals_.push_back(RevealRecord{std::string(label), -1, a.size()});
  return v;
}

Result<std::vector<Fp>> Engine::OpenTo(int receiver, const Shares& a, std::string_view label) {
  const int n = parties(), me = self();
  if (receiver < 0 || receiver >= n) return Status::InvalidArgument("OpenTo: no such party");
  PA_RETURN_IF_ERROR(VerifyIfPending(label));
  std::vector<std::vector<Fp>> out(n);
  out[receiver] = a;
  if (me != receiver && !a.empty() && CheatNow(CheatPhase::kOutput)) {
    ApplyCheat(out[receiver], 0, a.size());
  }
  out[me] = a;
  const PartySet send_to = me == receiver ? 0 : Bit(receiver);
  const PartySet recv_from = me == receiver ? AllParties(n) : 0;
  PA_ASSIGN_OR_RETURN(auto in, Exchange(out, send_to, recv_from, std::vector<size_t>(n, a.size())));
  reveals_.push_back(RevealRecord{std::string(label), endpoints_[receiver], a.size()});
  if (me != receiver) return std::vector<Fp>{};
  return Reconstruct(in, a.size());
}

int Engine::RandomIntegerSlackBits() const {
  if (RandomIntegersFromBits()) return 0;
  const uint64_t summands = use_prss_ ? Prss::CoalitionCount(parties(), threshold())
                                      : static_cast<uint64_t>(threshold() + 1);
  return summands <= 1 ? 0 : 64 - std::countl_zero(summands - 1);
}

Result<std::vector<Fp>> Engine::OpenToEach(const std::vector<Shares>& per_receiver,
                                           std::string_view label) {
  const int n = parties(), me = self();
  if (static_cast<int>(per_receiver.size()) != n) {
    return Status::InvalidArgument("OpenToEach: one entry per party expected");
  }
  PA_RETURN_IF_ERROR(VerifyIfPending(label));
  std::vector<std::vector<Fp>> out(n);
  PartySet send_to = 0;
  for (int j = 0; j < n; ++j) {
    if (j != me && !per_receiver[j].empty()) {
      out[j] = per_receiver[j];
      send_to |= Bit(j);
    }
  }
  if (send_to != 0 && CheatNow(CheatPhase::kOutput)) {
    const int victim = options_.test_cheat.victim;
    for (int j = 0; j < n; ++j) {
      if ((send_to & Bit(j)) && (victim < 0 || j == victim)) ApplyCheat(out[j], 0, out[j].size());
    }
  }
  out[me] = per_receiver[me];
  const size_t mine = per_receiver[me].size();
  const PartySet recv_from = mine > 0 ? AllParties(n) : 0;
  PA_ASSIGN_OR_RETURN(auto in, Exchange(out, send_to, recv_from, std::vector<size_t>(n, mine)));
  for (int j = 0; j < n; ++j) {
    if (!per_receiver[j].empty()) {
      reveals_.push_back(RevealRecord{std::string(label), endpoints_[j], per_receiver[j].size()});
    }
  }
  if (mine == 0) return std::vector<Fp>{};
  return Reconstruct(in, mine);
}

Result<std::vector<Shares>> Engine::ReceiveClientInputs(const std::vector<int>& clients,
                                                        size_t count) {
  if (aborted_) return *aborted_;
  if (!setup_done_) return Status::FailedPrecondition("client inputs before Setup");
  std::vector<Shares> rows;
  const auto deadline = Clock::now() + options_.receive_timeout;
  for (int c : clients) {
    if (std::find(endpoints_.begin(), endpoints_.end(), c) != endpoints_.end() || c < 0 ||
        c >= transport_.parties()) {
      return Status::InvalidArgument("client " + std::to_string(c) + " is not a client endpoint");
    }
    Result<Bytes> r = transport_.Receive(c, options_.session, kClientInputStep, deadline);
    if (!r.ok()) return Fail(r.status(), c);
    stats_.bytes_received += r->size();
    ++stats_.messages_received;
    Result<std::vector<Fp>> d = DecodeElements(field(), *r, count);
    SecureWipe(r->data(), r->size());
    if (!d.ok()) return Fail(d.status(), c);
    rows.push_back(std::move(d).value());
    // Malicious mode: a client's shares are checked to lie on degree-t polynomials, as every
    // dealt input (Verify's masked combination, opened against all members' shares).
    RecordDealt(rows.back());
    reveals_.push_back(RevealRecord{"client input", c, count, true});
  }
  return rows;
}

Status Engine::SendClientOutputs(const std::vector<int>& clients,
                                 const std::vector<Shares>& per_client,
                                 const std::vector<Fp>& public_values, std::string_view label) {
  if (aborted_) return *aborted_;
  if (per_client.size() != clients.size()) {
    return Status::InvalidArgument("SendClientOutputs: one entry per client expected");
  }
  PA_RETURN_IF_ERROR(VerifyIfPending(label));
  // TestCheat kOutput: to every client, or to the client whose transport index is the victim.
  const bool cheat = !clients.empty() && CheatNow(CheatPhase::kOutput);
  for (size_t k = 0; k < clients.size(); ++k) {
    Shares v = per_client[k];
    const int victim = options_.test_cheat.victim;
    if (cheat && (victim < 0 || victim == clients[k])) ApplyCheat(v, 0, per_client[k].size());
    v.insert(v.end(), public_values.begin(), public_values.end());
    Bytes frame = EncodeElements(field(), v);
    SecureWipe(v.data(), v.size() * sizeof(Fp));
    stats_.bytes_sent += frame.size();
    ++stats_.messages_sent;
    // A client that cannot be reached loses its output; the session goes on for the others
    // (its output shares are worth nothing without every member's).
    Status s = transport_.Send(clients[k], options_.session, kClientOutputStep, std::move(frame));
    if (!s.ok()) {
      ++stats_.outputs_dropped;
      continue;
    }
    reveals_.push_back(RevealRecord{std::string(label), clients[k], per_client[k].size()});
  }
  return Status::Ok();
}

Status Engine::Abort(const Status& reason) { return Fail(reason, Culprit(self())); }

Result<Shares> Engine::Random(size_t count) {
  PA_ASSIGN_OR_RETURN(auto both, RandomElementsAndIntegers(count, 0, 1));
  return std::move(both.first);
}

Result<Shares> Engine::RandomIntegers(size_t count, int bits) {
  PA_ASSIGN_OR_RETURN(auto both, RandomElementsAndIntegers(0, count, bits));
  return std::move(both.second);
}

Result<std::pair<Shares, Shares>> Engine::RandomElementsAndIntegers(size_t elements,
                                                                    size_t integers, int bits) {
  if (aborted_) return *aborted_;
  if (!setup_done_) return Status::FailedPrecondition("random sharing before Setup");
  if (bits < 1 || bits > 120) return Status::InvalidArgument("random integer width out of range");
  stats_.random_elements += elements + integers;
  if (use_prss_) {
    Shares r(elements), z(integers);
    prss_->RandomShares(prss_counter_, elements, r.data());
    prss_counter_ += Prss::RandomCounters(elements);
    prss_->RandomIntegerShares(prss_counter_, integers, bits, z.data());
    prss_counter_ += Prss::RandomCounters(integers);
    return std::make_pair(std::move(r), std::move(z));
  }
  if (integers > 0 && RandomIntegersFromBits()) {
    return Status::FailedPrecondition(
        "random integers in malicious mode without PRSS are made from random bits "
        "(Engine::RandomIntegersFromBits)");
  }
  PA_ASSIGN_OR_RETURN(auto both, InteractiveElementsAndIntegers(elements, integers, bits,
                                                                /*cheat=*/true));
  // Malicious mode: a dealer may deal off its polynomial; the sharings extracted are checked
  // like dealt inputs (degree t on all N shares) before anything they touch is revealed.
  RecordDealt(both.first);
  return both;
}

// One round. Elements: every party deals B = ceil(elements / (N - t)) seeded sharings anchored
// at its own random share, and a Vandermonde matrix extracts N - t per N dealt (as
// DealtDoubleSharings). Integers: parties 0..t each deal a seeded sharing of a random integer of
// `bits` bits, anchored at the integer; the sums are random as long as one contributor is
// honest. Counters: elements at c .. c + B - 1, integers at c + B .. c + B + integers - 1. The
// frame to peer k > t holds its B element shares, then (from contributors) its integer shares.
Result<std::pair<Shares, Shares>> Engine::InteractiveElementsAndIntegers(size_t elements,
                                                                         size_t integers,
                                                                         int bits, bool cheat) {
  Dealing d = DealOut(elements, integers, bits, cheat);
  auto in = Exchange(d.out, d.send_to, d.recv_from, d.expected);
  if (!in.ok()) {
    WipeDealing(d);
    return in.status();
  }
  return DealIn(d, *in);
}

Engine::Dealing Engine::DealOut(size_t elements, size_t integers, int bits, bool cheat) {
  const Field& f = field();
  const int n = parties(), t = threshold(), me = self();
  const size_t per = static_cast<size_t>(n - t);
  Dealing d;
  d.elements = elements;
  d.integers = integers;
  d.B = (elements + per - 1) / per;
  const size_t B = d.B;
  const uint64_t c = deal_counter_;
  d.counter = c;
  deal_counter_ += B + integers;
  const size_t mine = B + (me <= t ? integers : 0);  // values this party deals
  std::vector<std::vector<Fp>> seeded(t);
  d.out.resize(n);
  for (int k = 1; k <= t; ++k) seeded[k - 1] = SeededTo(SeededPeer(me, k, n), c, mine);
  for (int k = t + 1; k < n; ++k) d.out[SeededPeer(me, k, n)].resize(mine);
  d.dealt_me.resize(mine);
  std::vector<Fp> st(t), derived(n - t);
  Prg::Seed raw;
  // TestCheat (kBits with victim -1, a contributor of random integers): every integer it deals
  // is shifted down by delta, a consistent sharing of a value outside [0, 2^bits): what
  // malicious mode prevents by taking random integers from bits (RandomIntegersFromBits).
  const bool cheat_now = cheat && mine > 0 && CheatNow(CheatPhase::kBits);
  const bool cheat_integers =
      cheat_now && integers > 0 && me <= t && options_.test_cheat.victim < 0;
  if (cheat_integers) stats_.test_cheats = 1;
  for (size_t v = 0; v < mine; ++v) {
    for (int k = 0; k < t; ++k) st[k] = seeded[k][v];
    if (v < B) {
      d.dealt_me[v] = rng_.RandomElement(f);
      ApplySeededSharing(f, *deal_t_random_, d.dealt_me[v], st.data(), derived.data());
    } else {
      rng_.Fill(raw.data(), raw.size());
      Fp secret = f.FromU128(LoadLittleEndian128(raw.data()) &
                             ((static_cast<u128>(1) << bits) - 1));
      if (cheat_integers) secret = f.Sub(secret, f.FromU128(options_.test_cheat.delta));
      ApplySeededSharing(f, *deal_t_given_, secret, st.data(), derived.data());
      d.dealt_me[v] = derived[0];
    }
    for (int k = t + 1; k < n; ++k) d.out[SeededPeer(me, k, n)][v] = derived[k - t];
  }
  SecureWipe(raw.data(), raw.size());
  for (auto* v : {&st, &derived}) SecureWipe(v->data(), v->size() * sizeof(Fp));
  for (auto& v : seeded) SecureWipe(v.data(), v.size() * sizeof(Fp));
  // TestCheat (kBits, malicious mode's random sharings): one receiver's share off the dealt
  // polynomial, so the honest shares of what the Vandermonde matrix extracts are inconsistent.
  if (cheat_now && !cheat_integers) {
    const int v = options_.test_cheat.victim;
    const int victim = v >= 0 && v < n && v != me ? v : SeededPeer(me, n - 1, n);
    if (!d.out[victim].empty()) ApplyCheat(d.out[victim], 0, mine);
  }
  d.expected.assign(n, 0);
  for (int j = 0; j < n; ++j) {
    if (j == me) continue;
    if (mine > 0 && SeededPosition(me, j, n) > t) d.send_to |= Bit(j);
    if (SeededPosition(j, me, n) > t) d.expected[j] = B + (j <= t ? integers : 0);
    if (d.expected[j] > 0) d.recv_from |= Bit(j);
  }
  return d;
}

void Engine::WipeDealing(Dealing& d) {
  for (auto& v : d.out) SecureWipe(v.data(), v.size() * sizeof(Fp));
  SecureWipe(d.dealt_me.data(), d.dealt_me.size() * sizeof(Fp));
}

std::pair<Shares, Shares> Engine::DealIn(Dealing& d, std::vector<std::vector<Fp>>& in) {
  const Field& f = field();
  const int n = parties(), t = threshold(), me = self();
  const size_t B = d.B, integers = d.integers;
  for (auto& v : d.out) SecureWipe(v.data(), v.size() * sizeof(Fp));
  std::vector<std::vector<Fp>> dealt(n);
  for (int j = 0; j < n; ++j) {
    const size_t count = B + (j <= t ? integers : 0);
    if (j == me) {
      dealt[j] = std::move(d.dealt_me);
    } else if (SeededPosition(j, me, n) > t) {
      dealt[j] = std::move(in[j]);
    } else {
      dealt[j] = SeededFrom(j, d.counter, count);
    }
  }
  Shares z(integers, f.Zero());
  for (int j = 0; j <= t; ++j) {
    for (size_t k = 0; k < integers; ++k) z[k] = f.Add(z[k], dealt[j][B + k]);
  }
  Shares r = VandermondeExtract(dealt, d.elements);
  for (auto& v : dealt) SecureWipe(v.data(), v.size() * sizeof(Fp));
  return std::make_pair(std::move(r), std::move(z));
}

Status Engine::Finish() {
  if (aborted_) return *aborted_;
  const int n = parties();
  auto in = Exchange(std::vector<std::vector<Fp>>(n), AllParties(n), AllParties(n),
                     std::vector<size_t>(n, 0));
  if (!in.ok()) return in.status();
  transport_.EndSession(options_.session);
  return Status::Ok();
}

}  // namespace privauction
