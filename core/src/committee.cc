#include "privauction/committee.h"

#include <algorithm>
#include <string>

#include "privauction/abort_agreement.h"
#include "privauction/wire.h"

namespace privauction {

Status CheckCommittee(const std::vector<int>& committee, int endpoints) {
  if (committee.size() < 3) {
    return Status::InvalidArgument("a committee needs at least 3 members (t >= 1), got " +
                                   std::to_string(committee.size()));
  }
  for (size_t k = 0; k < committee.size(); ++k) {
    if (committee[k] < 0 || committee[k] >= endpoints) {
      return Status::InvalidArgument("committee member " + std::to_string(committee[k]) +
                                     " is not one of the " + std::to_string(endpoints) +
                                     " parties");
    }
    if (k > 0 && committee[k] <= committee[k - 1]) {
      return Status::InvalidArgument("committee members must be distinct and in ascending order");
    }
  }
  return Status::Ok();
}

CommitteeClient::CommitteeClient(const Shamir& shamir, Transport& transport, Prg& rng,
                                 std::vector<int> committee, ClientOptions options)
    : shamir_(shamir),
      transport_(transport),
      rng_(rng),
      committee_(std::move(committee)),
      options_(options) {}

Status CommitteeClient::Fail(const Status& local, int culprit, uint64_t step,
                             std::string_view where) {
  if (aborted_) return *aborted_;
  AbortInfo mine;
  if (local.abort_info()) {
    mine = *local.abort_info();
  } else {
    mine = AbortInfo{options_.session, step, culprit, local.code(), self()};
  }
  const AbortInfo agreed = AgreeAbort(transport_, mine, committee_, options_.abort_grace);
  transport_.EndSession(options_.session);
  const bool mine_agreed = agreed.reporter == self() && agreed.cause == local.code();
  aborted_ = Status::Aborted(agreed, mine_agreed ? where : std::string_view());
  return *aborted_;
}

Status CommitteeClient::Abort(const Status& reason) {
  return Fail(reason, self(), kClientInputStep);
}

Status CommitteeClient::SendInputs(const std::vector<Fp>& values) {
  if (aborted_) return *aborted_;
  const int C = shamir_.parties();
  if (static_cast<int>(committee_.size()) != C) {
    return Status::InvalidArgument("the committee list does not match the sharing's parties");
  }
  if (std::find(committee_.begin(), committee_.end(), self()) != committee_.end()) {
    return Status::InvalidArgument("a committee member inputs through its engine, not as a client");
  }
  const uint64_t drawn = rng_.bytes_drawn();
  std::vector<std::vector<Fp>> out = shamir_.ShareEach(values, rng_);
  stats_.prg_bytes += rng_.bytes_drawn() - drawn;
  const TestCheat& cheat = options_.test_cheat;
  if (cheat.phase == CheatPhase::kInput && !values.empty()) ++stats_.test_cheat_rounds;
  if (cheat.phase == CheatPhase::kInput && cheat.occurrence == 0 && !values.empty()) {
    // To one member (the same error to all would only change this client's own input).
    const int victim = cheat.victim >= 0 && cheat.victim < C ? cheat.victim : 0;
    Fp& x = out[victim][cheat.element % values.size()];
    x = field().Add(x, field().FromU128(cheat.delta));
    stats_.test_cheats = 1;
  }
  Status result = Status::Ok();
  for (int j = 0; j < C; ++j) {
    Bytes frame = EncodeElements(field(), out[j]);
    SecureWipe(out[j].data(), out[j].size() * sizeof(Fp));
    if (!result.ok()) continue;  // wipe the rest; nothing more is sent
    stats_.bytes_sent += frame.size();
    ++stats_.messages_sent;
    Status s = transport_.Send(committee_[j], options_.session, kClientInputStep, std::move(frame));
    if (!s.ok()) result = Fail(s, committee_[j], kClientInputStep);
  }
  return result;
}

Result<std::vector<Fp>> CommitteeClient::ReceiveOutputs(size_t secret_count, size_t public_count) {
  if (aborted_) return *aborted_;
  const int C = static_cast<int>(committee_.size());
  std::vector<std::vector<Fp>> in(C);
  const auto deadline = Clock::now() + options_.output_timeout;
  for (int j = 0; j < C; ++j) {
    Result<Bytes> r =
        transport_.Receive(committee_[j], options_.session, kClientOutputStep, deadline);
    if (!r.ok()) return Fail(r.status(), committee_[j], kClientOutputStep);
    stats_.bytes_received += r->size();
    ++stats_.messages_received;
    Result<std::vector<Fp>> d = DecodeElements(field(), *r, secret_count + public_count);
    SecureWipe(r->data(), r->size());
    if (!d.ok()) return Fail(d.status(), committee_[j], kClientOutputStep);
    in[j] = std::move(d).value();
  }
  Result<std::vector<Fp>> out = Combine(in, secret_count, public_count);
  for (auto& v : in) SecureWipe(v.data(), v.size() * sizeof(Fp));
  transport_.EndSession(options_.session);
  return out;
}

// Secrets from the first t + 1 shares, every further share checked against them; the public
// values must be the same from every member.
Result<std::vector<Fp>> CommitteeClient::Combine(const std::vector<std::vector<Fp>>& in,
                                                 size_t secret_count, size_t public_count) {
  const Field& f = field();
  const int C = shamir_.parties(), t = shamir_.threshold();
  const auto weights = shamir_.LagrangeAtZero(AllParties(t + 1));
  const auto& ext = shamir_.ExtrapolationMatrix();
  std::vector<Fp> out(secret_count, f.Zero());
  for (size_t k = 0; k < secret_count; ++k) {
    for (int j = 0; j <= t; ++j) out[k] = f.Add(out[k], f.Mul((*weights)[j], in[j][k]));
    for (int i = t + 1; i < C; ++i) {
      Fp predicted = f.Zero();
      for (int j = 0; j <= t; ++j) predicted = f.Add(predicted, f.Mul(ext[i - t - 1][j], in[j][k]));
      if (!(predicted == in[i][k])) {
        SecureWipe(out.data(), out.size() * sizeof(Fp));
        // With C >= 2t + 1 members the honest shares fix the polynomial: a member deviated.
        return Fail(options_.security == Security::kMalicious
                        ? Status::Integrity("the shares of this client's output are not on one "
                                            "degree-t polynomial")
                        : Status::DataLoss("the committee's output shares are inconsistent"),
                    -1, kClientOutputStep, "outputs, this client's check of its shares");
      }
    }
  }
  for (size_t k = secret_count; k < secret_count + public_count; ++k) {
    for (int i = 1; i < C; ++i) {
      if (!(in[i][k] == in[0][k])) {
        return Fail(Status::DataLoss("committee members sent different public values"),
                    committee_[i], kClientOutputStep);
      }
    }
    out.push_back(in[0][k]);
  }
  return out;
}

}  // namespace privauction
