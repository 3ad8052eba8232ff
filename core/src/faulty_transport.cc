#include "privauction/faulty_transport.h"

#include <thread>

#include "privauction/wire.h"

namespace privauction {

void FaultyTransport::Cheat(int to, Bytes& payload) {
  const size_t w = field_->byte_width();
  if (payload.size() < 4 + w) return;
  const size_t count = (payload.size() - 4) / w;
  uint8_t* at = payload.data() + 4 + (plan_.test_cheat_element % count) * w;
  Result<Fp> v = field_->Deserialize(at);
  if (!v.ok()) return;
  const Field& f = *field_;
  Fp delta = f.FromU128(plan_.test_cheat_delta);
  if (plan_.test_cheat_consistent) {
    const Fp ratio = f.Mul(f.FromInt(to + 1), f.Inv(f.FromInt(inner_.self() + 1)));
    delta = f.Mul(delta, f.Sub(f.One(), ratio));
  }
  f.Serialize(f.Add(*v, delta), at);
  ++cheated_;
}

Status FaultyTransport::Send(int to, uint64_t session, uint64_t step, Bytes payload) {
  if (step == plan_.pause_at_step && !paused_) {
    paused_ = true;
    std::this_thread::sleep_for(plan_.pause_for);
  }
  if (step >= plan_.stall_at_step) {
    stalled_ = true;
    const Clock::time_point give_up = Clock::now() + plan_.stall_limit;
    while (Clock::now() < give_up) {
      for (const auto& [from, encoded] :
           inner_.CollectAborts(session, Clock::now() + std::chrono::milliseconds(50))) {
        Result<AbortInfo> info = DecodeAbort(encoded, session, inner_.parties());
        if (info.ok()) return Status::Aborted(*info);
      }
    }
    return Status::DeadlineExceeded("stalled on purpose (test fault) and no abort came");
  }
  if (step >= plan_.drop_from_step && to >= 0 && to < 64 && (plan_.drop_to >> to) & 1) {
    ++dropped_;
    return Status::Ok();  // silently lost, as on a dead link
  }
  if (step == plan_.corrupt_at_step && !payload.empty()) {
    payload.pop_back();
    payload[0] ^= 0x5a;
    ++corrupted_;
  }
  if (step == plan_.test_cheat_step && field_ != nullptr && to >= 0 && to < 64 &&
      (plan_.test_cheat_to >> to) & 1) {
    Cheat(to, payload);
  }
  return inner_.Send(to, session, step, std::move(payload));
}

}  // namespace privauction
