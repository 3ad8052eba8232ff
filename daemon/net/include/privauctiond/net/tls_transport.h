// TlsTransport: the core's Transport over the TLS peer mesh, so the engine and the auction run
// unchanged between real processes and machines.
//
// Frames from the mesh are parked in a Mailbox keyed by (session, step, sender); a link that goes
// down marks its peer lost, so a receiver waiting on it returns Unavailable at once (the engine
// turns that into the session's agreed abort). Send copies the payload into one link frame and
// never blocks: a down link or a full queue is Unavailable. Set-up proposals (session_setup.h)
// use the reserved step kSetupStep and travel as kSetup frames.
//
// Thread-safety: Send/Receive/... from the party's thread; the mesh side from io threads.
#pragma once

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
  void SendAbort(uint64_t session, const Bytes& encoded_abort) override;
  std::vector<std::pair<int, Bytes>> CollectAborts(uint64_t session,
                                                   privauction::Clock::time_point until) override;
  void EndSession(uint64_t session) override;

  // MeshListener
  void OnMeshFrame(int peer, LinkFrame frame) override;
  void OnLinkState(int peer, bool up) override;

  privauction::Mailbox& mailbox() { return mailbox_; }

 private:
  PeerMesh& mesh_;
  privauction::Mailbox mailbox_;
  uint64_t max_parked_;
  bool attached_;
};

}  // namespace privauctiond::net
