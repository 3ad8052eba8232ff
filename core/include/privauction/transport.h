// Transport: the only way parties talk. Frames are byte strings keyed by (session, step, sender).
//
// Assumes authenticated, confidential, integrity-protected links (the TLS mesh of the daemon, or
// the in-process network of tests); the core adds framing checks but no cryptography of its own.
// A frame that arrives before its receiver asks for it is parked. Every receive has a deadline.
// An abort frame for a session wakes every receiver of that session, so that one party's
// failure ends the session everywhere instead of leaving peers waiting.
//
// Implementations: InMemoryTransport (N parties in one process, in_memory_transport.h),
// FaultyTransport (wraps any Transport to drop, delay or corrupt frames, faulty_transport.h),
// and the daemon's TLS mesh.
#pragma once

#include <chrono>
#include <cstdint>
#include <vector>

#include "privauction/status.h"

namespace privauction {

using Clock = std::chrono::steady_clock;
using Bytes = std::vector<uint8_t>;

enum class FrameType : uint8_t {
  kData = 1,   // protocol payload for one (session, step)
  kAbort = 2,  // the sender aborts the session; payload is an encoded AbortInfo (wire.h)
};

struct Frame {
  FrameType type = FrameType::kData;
  uint64_t session = 0;
  uint64_t step = 0;
  int from = -1;
  Bytes payload;
};

class Transport {
 public:
  virtual ~Transport() = default;

  // This party's index in [0, parties()).
  virtual int self() const = 0;
  virtual int parties() const = 0;

  // Queue a data frame for party `to` (to != self). Does not block on the receiver. The
  // transport owns `payload` from here: payloads carry shares and, at set-up, PRSS keys, so an
  // implementation wipes every copy it makes or drops (encoded frames once written, read
  // buffers, parked frames it discards); the receiver wipes what it takes. Errors:
  // Unavailable when the link is down or its bounded queue is full; InvalidArgument for a bad
  // party index. On error nothing was sent.
  virtual Status Send(int to, uint64_t session, uint64_t step, Bytes payload) = 0;

  // Wait for the data frame (session, step, from). Returns its payload; Aborted (with the
  // sender's AbortInfo) as soon as an abort frame for `session` is there from anyone;
  // DeadlineExceeded when `deadline` passes first; Unavailable when the link to `from` is lost.
  // The frame is consumed.
  virtual Result<Bytes> Receive(int from, uint64_t session, uint64_t step,
                                Clock::time_point deadline) = 0;

  // Tell every other party that this party aborts `session` (best effort, never blocks long).
  virtual void SendAbort(uint64_t session, const Bytes& encoded_abort) = 0;

  // Abort frames for `session` received so far, waiting until `until` for more (returns early
  // once one has arrived from every other party). Each entry is (sender, payload).
  virtual std::vector<std::pair<int, Bytes>> CollectAborts(uint64_t session,
                                                           Clock::time_point until) = 0;

  // Forget every parked frame of `session` (called when a session ends either way).
  virtual void EndSession(uint64_t session) = 0;
};

}  // namespace privauction
