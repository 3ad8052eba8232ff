// Party order for the MPC core: the core wants the robots as parties 0..n-1 and the helpers
// after them, while the mesh numbers every peer by its sorted id. PartyOrder is that public
// permutation (robots sorted by id, then helpers sorted by id), the same on every daemon.
//
// OrderedTransport wraps the mesh's Transport for one auction session and renumbers parties by
// the permutation, so the core runs unchanged. It also
//  - sets aside set-up proposals (net::kSetupStep) of any other session (a stale one left by
//    an earlier set-up that failed part-way, or a later one from a peer already ahead), so they
//    never fail this session's set-up and a later set-up still finds its own;
//  - waits in short slices so that Cancel() (daemon stopping) ends a blocked receive at once
//    with an abort blamed on this party (the peers then read that this daemon stopped). A
//    DeadlineExceeded that the base returns before the slice's end is the base's own verdict
//    (the TLS transport's progress bound) and is passed on; the base sees the repeated calls
//    as one wait (TlsTransport::Receive).
//
// Thread-safety: Send/Receive/... from the auction's worker thread; Cancel from any thread.
#pragma once

#include <algorithm>
#include <atomic>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "privauction/transport.h"
#include "privauctiond/config.h"

namespace privauctiond {

struct PartyOrder {
  std::vector<std::string> ids;  // core order: robots sorted, then helpers sorted
  std::vector<PeerRole> roles;   // per core index
  std::vector<int> to_mesh;      // core index -> mesh index
  std::vector<int> to_core;      // mesh index -> core index
  int robots = 0;
  int helpers = 0;
  // Committee mode: the core indices of the committee, ascending (empty: every party computes).
  std::vector<int> committee;
  // `mesh_ids` sorted (the mesh's fleet); role_of(id) for each; `committee` the member ids
  // (AuctionConfig::committee), all in `mesh_ids`.
  static PartyOrder Make(const std::vector<std::string>& mesh_ids,
                         const std::vector<PeerRole>& mesh_roles,
                         const std::vector<std::string>& committee = {});
  // The order of one auction's participants (doc/daemon.md, "Participants"): as Make, over
  // the mesh indices with participant[i] set only; to_core is -1 for every other peer, and a
  // committee member outside the participants is no member of this order.
  static PartyOrder Among(const std::vector<std::string>& mesh_ids,
                          const std::vector<PeerRole>& mesh_roles,
                          const std::vector<std::string>& committee,
                          const std::vector<bool>& participant);
  int parties() const { return static_cast<int>(ids.size()); }
  bool member(int core) const {
    return committee.empty() ||
           std::find(committee.begin(), committee.end(), core) != committee.end();
  }
};

// Set-up proposals of other sessions that a set-up read while waiting for its own (a later
// session's, sent by a peer that is already one auction ahead): kept for the set-up of that
// session, a few per peer (mesh index), oldest dropped. Thread-safe.
class ProposalStash {
 public:
  static constexpr size_t kPerPeer = 8;
  void Put(int peer, uint64_t session, privauction::Bytes proposal);
  std::optional<privauction::Bytes> Take(int peer, uint64_t session);

 private:
  std::mutex mu_;
  std::map<int, std::deque<std::pair<uint64_t, privauction::Bytes>>> stash_;
};

class OrderedTransport final : public privauction::Transport {
 public:
  // `base` is the mesh transport (mesh indices); it, `order` and `stash` must outlive this.
  OrderedTransport(privauction::Transport& base, const PartyOrder& order, uint64_t session,
                   ProposalStash& stash);

  // The participants only: this daemon must be one (order.to_core[base.self()] >= 0).
  int self() const override { return order_.to_core[base_.self()]; }
  int parties() const override { return order_.parties(); }
  privauction::Status Send(int to, uint64_t session, uint64_t step,
                           privauction::Bytes payload) override;
  privauction::Result<privauction::Bytes> Receive(
      int from, uint64_t session, uint64_t step,
      privauction::Clock::time_point deadline) override;
  void SendAbort(uint64_t session, const privauction::Bytes& encoded_abort) override;
  std::vector<std::pair<int, privauction::Bytes>> CollectAborts(
      uint64_t session, privauction::Clock::time_point until) override;
  void EndSession(uint64_t session) override;

  // Every receive from now on (and one under way) returns Aborted, blamed on this party, with
  // cause Unavailable. Any thread; idempotent.
  void Cancel() { cancelled_ = true; }
  bool cancelled() const { return cancelled_.load(); }

  // For progress (any thread): the step of the last data frame sent after set-up, and the
  // payload bytes of those frames.
  uint64_t last_step() const { return last_step_.load(std::memory_order_relaxed); }
  uint64_t bytes_sent() const { return bytes_sent_.load(std::memory_order_relaxed); }

 private:
  privauction::Transport& base_;
  const PartyOrder& order_;
  uint64_t session_;
  ProposalStash& stash_;
  std::atomic<bool> cancelled_{false};
  std::atomic<uint64_t> last_step_{0};
  std::atomic<uint64_t> bytes_sent_{0};
};

}  // namespace privauctiond
