// LoopbackFleet: N mesh endpoints in one process, over real TLS on 127.0.0.1, with a throwaway
// fleet CA made on the spot. For tests, benchmarks and `privauction-sim --transport tls`.
//
// Party i has id "<prefix>NN" (so sorted ids give index order), its own io thread, privauctiond::net::PeerMesh and
// privauctiond::net::TlsTransport. With relay options set, every link runs through a DelayRelay (one per pair, in
// front of the accepting side), which adds latency, jitter, a rate limit or corruption.
//
// Not for production: every party's key lives in one address space.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <spdlog/logger.h>

#include "privauction/status.h"
#include "privauction/testkit/delay_relay.h"
#include "privauctiond/net/peer_mesh.h"
#include "privauction/testkit/pki.h"
#include "privauctiond/net/tls_identity.h"
#include "privauctiond/net/tls_transport.h"

namespace privauction::testkit {

struct LoopbackFleetOptions {
  int parties = 3;
  std::string id_prefix = "p";
  privauctiond::net::LinkTiming timing;
  std::chrono::milliseconds connect_timeout{20000};
  // MeshOptions::max_pending_per_address of every party (every party dials from 127.0.0.1).
  int max_pending_per_address = privauctiond::net::MeshOptions{}.max_pending_per_address;
  std::optional<RelayOptions> relay;
  // Committee mode: the party indices of the committee. Two parties outside it keep no link
  // (MeshOptions::unlinked), as daemons do. Empty: the full mesh.
  std::vector<int> committee;
  // Where the endpoints log (one logger per party is derived from its sinks); null: stderr,
  // warnings and errors only.
  std::shared_ptr<spdlog::logger> log;
};

class LoopbackFleet {
 public:
  // Makes the PKI, starts every endpoint, dials, and waits until every link is up (or fails
  // with DeadlineExceeded naming a missing link).
  static privauction::Result<std::unique_ptr<LoopbackFleet>> Start(
      const LoopbackFleetOptions& options);
  ~LoopbackFleet();

  int parties() const { return static_cast<int>(parties_.size()); }
  const std::string& id(int i) const { return ids_[i]; }
  const std::vector<std::string>& ids() const { return ids_; }
  privauctiond::net::PeerMesh& mesh(int i) { return *parties_[i]->mesh; }
  privauctiond::net::TlsTransport& transport(int i) { return *parties_[i]->transport; }
  std::vector<privauction::Transport*> transports();
  const TestPki& pki() const { return pki_; }
  // The fleet's CA and the credentials of party i (for tests that play an outside peer).
  privauctiond::net::TlsCredentials credentials(int i) const { return parties_[i]->credentials; }

  // Wall time from the first dial until every link was up, and each link's TLS handshake
  // (dialer side, one entry per linked pair).
  double connect_ms() const { return connect_ms_; }
  std::vector<double> handshake_ms() const;
  // Relay in front of party `to` for the link dialed by `from` (null without relays).
  DelayRelay* relay(int from, int to);

  // Party i vanishes as a crashed process would: its listener and links close at once (no
  // abort frame, no TLS close_notify) and its io thread stops.
  void Kill(int i);

 private:
  struct Party {
    privauctiond::net::TlsCredentials credentials;
    std::unique_ptr<privauctiond::net::IoThread> io;
    std::unique_ptr<privauctiond::net::PeerMesh> mesh;
    std::unique_ptr<privauctiond::net::TlsTransport> transport;
  };
  explicit LoopbackFleet(TestPki pki) : pki_(std::move(pki)) {}

  TestPki pki_;
  std::vector<std::string> ids_;
  std::vector<std::unique_ptr<Party>> parties_;
  std::vector<std::vector<std::unique_ptr<DelayRelay>>> relays_;  // [from][to]
  double connect_ms_ = 0;
};

}  // namespace privauction::testkit
