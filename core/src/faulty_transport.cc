#include "privauction/faulty_transport.h"

#include <thread>

#include "privauction/wire.h"

namespace privauction {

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
  return inner_.Send(to, session, step, std::move(payload));
}

}  // namespace privauction
