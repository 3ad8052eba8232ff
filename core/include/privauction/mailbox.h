// Mailbox: the parking lot behind a Transport. Frames are delivered by the network side (any
// thread) and taken by the receiving party (one thread), keyed by (session, step, from); abort
// frames are kept per session. Shared by InMemoryTransport and the daemon's TLS transport.
// Thread-safe.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <tuple>
#include <utility>
#include <vector>

#include "privauction/transport.h"

namespace privauction {

class Mailbox {
 public:
  // `max_parked_bytes_per_sender` bounds what one sender can have parked at once (0: no bound).
  explicit Mailbox(int parties, uint64_t max_parked_bytes_per_sender = 0)
      : parties_(parties),
        max_parked_(max_parked_bytes_per_sender),
        lost_(parties, false),
        parked_bytes_(parties, 0) {}

  // Park a frame. Frames of sessions already ended are dropped. A second data frame with the
  // same key replaces nothing: it is dropped and counted as a duplicate. Returns false (and
  // drops the frame) when the sender's parked payload bytes would exceed the bound: the caller
  // should treat that sender as out of protocol.
  bool Deliver(Frame frame);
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

  uint64_t duplicates() const;
  size_t parked() const;
  uint64_t parked_bytes(int sender) const;

 private:
  using Key = std::tuple<uint64_t, uint64_t, int>;  // session, step, from
  int parties_;
  uint64_t max_parked_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<Key, Bytes> data_;
  std::map<uint64_t, std::vector<std::pair<int, Bytes>>> aborts_;
  std::vector<uint64_t> ended_;  // recently ended sessions (bounded)
  std::vector<bool> lost_;
  std::vector<uint64_t> parked_bytes_;  // per sender: data and abort payloads held
  uint64_t duplicates_ = 0;
};

}  // namespace privauction
