// Mailbox: the parking lot behind a Transport. Frames are delivered by the network side (any
// thread) and taken by the receiving party (one thread), keyed by (session, step, from); abort
// frames are kept per session. Shared by InMemoryTransport and the daemon's TLS transport.
// Thread-safe.
//
// What one sender can make a mailbox hold is bounded (MailboxLimits; doc/threat-model.md,
// "Hostile peers"): charged bytes (payload + kParkedFrameOverhead per frame), data frames,
// sessions, steps ahead of the receiver, and aborts. A frame beyond a bound, or an abort whose
// fields are out of range, is refused: Deliver returns the reason and the caller treats the
// sender as out of protocol (the TLS transport closes its link and drops what it parked).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <tuple>
#include <utility>
#include <vector>

#include "privauction/transport.h"

namespace privauction {

// What a parked frame costs beyond its payload (map node, vector header, allocator slack),
// charged against the byte bound so that a flood of empty frames is bounded in memory too.
inline constexpr uint64_t kParkedFrameOverhead = 256;

// Per-sender bounds; 0 means no bound. Steps at or above 2^63 (committee clients' steps and the
// daemon's set-up step, committee.h) are outside the step window; they count as frames.
struct MailboxLimits {
  uint64_t bytes_per_sender = 0;   // charged bytes of data and abort frames parked
  size_t frames_per_sender = 0;    // data frames parked
  size_t sessions_per_sender = 0;  // distinct sessions with data frames parked
  uint64_t step_window = 0;        // a data frame's step may be at most this far past the
                                   // receiver's latest step of its session (0 for others)
  // Sessions whose aborts are kept per sender: beyond, that sender's oldest are forgotten.
  size_t abort_sessions_per_sender = 8;
  // Abort frames per sender and session (0: parties + 1, which an honest sender never passes:
  // it re-announces only when it learns of a strictly earlier abort).
  size_t aborts_per_session = 0;
  // The receiver runs one session at a time (the daemon): when it first takes a frame of a
  // new session, data frames parked for every other session below 2^63 are dropped.
  bool one_session_at_a_time = false;

  // The bounds a daemon puts on a peer (TlsTransport): `bytes` as given.
  static MailboxLimits ForPeers(uint64_t bytes);
};

class Mailbox {
 public:
  // `max_parked_bytes_per_sender` bounds what one sender can have parked at once (0: no bound);
  // only that bound and the abort bounds apply.
  explicit Mailbox(int parties, uint64_t max_parked_bytes_per_sender = 0);
  Mailbox(int parties, const MailboxLimits& limits);

  // Park a frame. Frames of sessions already ended are dropped, and so is a second data frame
  // with the same key and an exact repeat of an abort (counted as duplicates): Ok. Returns an
  // error, and drops the frame, when it is out of protocol: a sender outside [0, parties), an
  // abort that does not decode (DataLoss; wire.h, DecodeAbort), a bound passed
  // (ResourceExhausted). The message names the bound or field, never payload bytes.
  Status Deliver(Frame frame);
  // Mark the link to `peer` lost (or back): receivers waiting on it return Unavailable.
  void SetLinkLost(int peer, bool lost);
  // Whether the link to `peer` is marked lost (out-of-range peers: false).
  bool LinkLost(int peer) const;

  // See Transport::Receive.
  Result<Bytes> Take(int from, uint64_t session, uint64_t step, Clock::time_point deadline);
  // See Transport::CollectAborts.
  std::vector<std::pair<int, Bytes>> CollectAborts(uint64_t session, int self,
                                                   Clock::time_point until);
  void EndSession(uint64_t session);
  // Drops everything parked from `sender` (data and aborts), e.g. after it flooded the box.
  void DropSender(int sender);
  // Drops the data frames parked from `sender`, keeping its (bounded) aborts (the abort
  // agreement still needs what the peer announced before it went). With `keep_current`, what a
  // lost link leaves: frames of the session this party runs and of the reserved steps stay
  // (they arrived whole, and a peer that finished first and went away sent its last ones just
  // before; the session's end drops them), frames of any other session go, and so do its
  // set-up proposals (session 0): a proposal parked from a link now gone is stale.
  void DropSenderData(int sender, bool keep_current = true);

  uint64_t duplicates() const;
  size_t parked() const;                     // data frames, all senders
  uint64_t parked_bytes(int sender) const;   // charged bytes (payloads + overhead)
  size_t parked_frames(int sender) const;    // data frames
  size_t abort_entries() const;              // abort frames kept, all senders and sessions

 private:
  using Key = std::tuple<uint64_t, uint64_t, int>;  // session, step, from
  struct Sender {
    uint64_t bytes = 0;
    size_t frames = 0;
    std::map<uint64_t, size_t> sessions;   // session -> data frames parked
    std::deque<uint64_t> abort_sessions;   // sessions with aborts kept, oldest first
  };
  Status DeliverAbort(Frame& frame, Sender& s, uint64_t charge);  // mu_ held
  Status DeliverData(Frame& frame, Sender& s, uint64_t charge);   // mu_ held
  void Uncharge(int sender, uint64_t session, size_t size, bool data);    // mu_ held
  void Release(int sender, uint64_t session, Bytes& payload, bool data);  // mu_ held
  void ForgetAborts(int sender, uint64_t session);                         // mu_ held
  void NoteTake(uint64_t session, uint64_t step);                          // mu_ held

  int parties_;
  MailboxLimits limits_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<Key, Bytes> data_;
  std::map<uint64_t, std::vector<std::pair<int, Bytes>>> aborts_;
  std::vector<uint64_t> ended_;  // recently ended sessions (bounded)
  std::vector<bool> lost_;
  std::vector<Sender> senders_;
  bool has_current_ = false;     // the receiver has taken a frame below 2^63
  uint64_t current_session_ = 0;
  uint64_t current_step_ = 0;    // the latest such step taken in current_session_
  uint64_t duplicates_ = 0;
};

}  // namespace privauction
