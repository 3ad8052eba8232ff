// TlsTransport: the core's Transport over the TLS peer mesh, so the engine and the auction run
// unchanged between real processes and machines.
//
// Frames from the mesh are parked in a Mailbox keyed by (session, step, sender); a link that goes
// down marks its peer lost, so a receiver waiting on it returns Unavailable at once (the engine
// turns that into the session's agreed abort).
//
// Failure detection (doc/threat-model.md, "Failures"): a peer is dead when its link is down,
// which the link decides (closed by the peer, or nothing at all received for dead_after; the io
// threads send heartbeats, so a computing peer keeps its link alive). A live peer that makes no
// progress is a separate, longer bound: every heartbeat and data frame tells this party which
// (session, step) its sender is at, and a Receive waiting for a peer whose step has not moved
// for the progress bound (measured from the later of the wait's start and the peer's last
// move) ends with DeadlineExceeded. The engine's deadline stays as an outer ceiling. A Receive
// of the same frame right after one that ended at its caller's deadline continues that wait
// (callers that wait in slices, to stay cancellable, keep the progress clock running). The
// progress bound is checked on entry and between the transport's own slices, so it ends a wait
// before the caller's deadline: that is how such a caller tells the two apart. Send copies the payload into one link frame and
// never blocks: a down link or a full queue is Unavailable. Set-up proposals (session_setup.h)
// use the reserved step kSetupStep and travel as kSetup frames.
//
// Thread-safety: Send/Receive/... from the party's thread; the mesh side from io threads.
#pragma once

#include <chrono>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "privauction/mailbox.h"
#include "privauction/transport.h"
#include "privauctiond/net/peer_mesh.h"

namespace privauctiond::net {

class TlsTransport final : public privauction::Transport, public MeshListener {
 public:
  // What one peer may have parked (frames for steps this party has not reached yet, aborts)
  // before its link is closed as out of protocol. An honest peer is at most a round or so
  // ahead, a few MB even at 10 x 10.
  static constexpr uint64_t kDefaultMaxParkedBytesPerPeer = uint64_t{256} << 20;

  // With `attach`, registers itself as the mesh's listener (call before mesh.Listen()); without,
  // the owner of the mesh's listener forwards frames and link changes to OnMeshFrame and
  // OnLinkState (the daemon's service does, for its control frames).
  explicit TlsTransport(PeerMesh& mesh,
                        uint64_t max_parked_bytes_per_peer = kDefaultMaxParkedBytesPerPeer,
                        bool attach = true);
  // Detaches from the mesh if it attached. Destroy only after the mesh's io thread has stopped
  // (a callback already running could otherwise still reach this object).
  ~TlsTransport() override;

  int self() const override { return mesh_.self_index(); }
  int parties() const override { return mesh_.parties(); }
  privauction::Status Send(int to, uint64_t session, uint64_t step, Bytes payload) override;
  privauction::Result<Bytes> Receive(int from, uint64_t session, uint64_t step,
                                     privauction::Clock::time_point deadline) override;
  // Also kept, the latest per session for the latest kRecentAborts sessions: a peer whose link
  // comes up gets them again, since one sent while its link was down was lost. A peer stopped (SIGSTOP) mid-auction and then
  // continued would otherwise wait for the aborted session until the progress bound: its links
  // come back at once, so it may never see them lost. A peer that has ended the session, or
  // never joins it, drops or parks the few bytes (Mailbox keeps one abort per sender and
  // session, and drops an exact repeat).
  void SendAbort(uint64_t session, const Bytes& encoded_abort) override;
  static constexpr size_t kRecentAborts = 4;
  std::vector<std::pair<int, Bytes>> CollectAborts(uint64_t session,
                                                   privauction::Clock::time_point until) override;
  void EndSession(uint64_t session) override;

  // MeshListener
  void OnMeshFrame(int peer, LinkFrame frame) override;
  void OnLinkState(int peer, bool up) override;
  // Whether this transport has been told that the link to `peer` is up (OnLinkState): what a
  // Receive from it goes by. Any thread.
  bool LinkUp(int peer) const { return peer != self() && !mailbox_.LinkLost(peer); }

  privauction::Mailbox& mailbox() { return mailbox_; }

  static constexpr std::chrono::milliseconds kDefaultProgressBound{300000};
  // How long a live peer may stay at one step while this party waits for it (0: no bound, only
  // the engine's ceiling). Any thread; applies from the next check of a waiting Receive.
  void SetProgressBound(std::chrono::milliseconds bound);

  // What the party thread is waiting for right now, for status lines. Any thread.
  struct WaitState {
    bool waiting = false;
    uint64_t session = 0;
    uint64_t step = 0;
    int peer = -1;  // mesh index
    std::string peer_id;
    privauction::Clock::time_point since{};  // the wait's start
    bool peer_up = false;
    bool peer_progress_known = false;  // a heartbeat or frame of this session came from it
    uint64_t peer_step = 0;
    privauction::Clock::time_point peer_moved{};  // when its step last changed
  };
  WaitState Waiting() const;

 private:
  struct PeerProgress {
    uint64_t session = 0;
    uint64_t step = 0;
    privauction::Clock::time_point moved{};
  };
  // A heartbeat or data frame said `peer` is at (session, step).
  void NotePeerProgress(int peer, uint64_t session, uint64_t step);
  void NoteLocalProgress(uint64_t session, uint64_t step);
  // DeadlineExceeded when peer `from` has not moved for the progress bound during a wait for
  // its (session, step) that began at `wait_start`.
  privauction::Status CheckProgress(int from, uint64_t session, uint64_t step,
                                    privauction::Clock::time_point wait_start) const;

  PeerMesh& mesh_;
  privauction::Mailbox mailbox_;
  bool attached_;
  mutable std::mutex mu_;
  std::chrono::milliseconds progress_bound_{kDefaultProgressBound};  // mu_
  std::vector<PeerProgress> progress_;                                // mu_, per mesh index
  WaitState wait_;                                                    // mu_
  bool wait_resumable_ = false;  // mu_: the last wait ended at its caller's deadline
  // mu_: (session, encoded link frame), oldest first.
  std::deque<std::pair<uint64_t, std::shared_ptr<const Bytes>>> recent_aborts_;
};

}  // namespace privauctiond::net
