#include "privauction/faulty_transport.h"

namespace privauction {

Status FaultyTransport::Send(int to, uint64_t session, uint64_t step, Bytes payload) {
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
