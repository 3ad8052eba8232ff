// PeerMesh: the full mesh of TLS links between the registered peers of a fleet (in committee
// mode, without the links between two clients: MeshOptions::unlinked).
//
// Party indices: the fleet is this peer plus its configured peers; sorting the ids gives each
// its party index, the same on every daemon. Dialing rule: of each pair, the peer whose id sorts
// first dials the other, so every pair has exactly one link. A connection from a peer that should
// have been dialed by us, or whose certificate names no expected peer, is closed and logged
// (once per source address and MeshOptions::refusal_log_interval, the others counted).
// Dialers reconnect with capped exponential backoff and jitter; a newer accepted link from the
// same peer replaces the older one (the peer restarted).
//
// Threading: all network work runs on the io_context the mesh is given (links on their own
// strands). Send, IsUp, WaitAllUp, Links and Stop may be called from any thread. The listener's
// callbacks run on io threads and must not block.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ssl/context.hpp>
#include <spdlog/logger.h>

#include "privauction/status.h"
#include "privauctiond/net/frame_codec.h"
#include "privauctiond/net/peer_link.h"

namespace privauctiond::net {

struct PeerAddress {
  std::string id;
  std::string host;  // name or address to dial (used only if this peer dials it)
  uint16_t port = 0;
};

struct MeshOptions {
  std::string self_id;
  std::string listen_host = "127.0.0.1";
  uint16_t listen_port = 0;  // 0: an ephemeral port (tests, simulator)
  std::vector<PeerAddress> peers;
  // Peers (ids among `peers`) this one keeps no link with: in committee mode a client links to
  // the committee members only (doc/daemon.md, "Committee mode"). Neither side dials, and a
  // connection from one of them is closed. Empty: the full mesh.
  std::vector<std::string> unlinked;
  LinkTiming timing;
  std::chrono::milliseconds backoff_initial{100};
  std::chrono::milliseconds backoff_max{10000};
  // Unauthenticated connections (accepted, certificate not yet verified) at once, in all and
  // per source address. A new connection is always taken: when a bound is hit, the oldest
  // pending connection (of that address, or of all) is closed to make room, so idle connections
  // from one address cannot lock every peer out; they cost each other their slots. A verified
  // connection holds no slot (its dialer may have it up already); until its hello it keeps
  // the handshake deadline, and a newer verified one from the same peer closes it.
  int max_pending_handshakes = 16;
  int max_pending_per_address = 4;
  // Refused connections (accepted, never authenticated), so that a flood of them cannot flood
  // the journal (doc/threat-model.md, "Links"): the first refusal from a source address is
  // logged (`connection from ADDR:PORT refused: REASON`), the others within
  // refusal_log_interval of it are counted, and one line when that interval ends gives their
  // number (`connection from ADDR: N more refused in the last 60 s (last: REASON)`); Stop ends
  // every open interval. 0: every refusal is logged. At most refusal_log_addresses addresses
  // are tracked; while each of them is inside its interval, the refusals from any other
  // address are only counted, all together, in one line per interval.
  std::chrono::milliseconds refusal_log_interval{60000};
  int refusal_log_addresses = 256;
};

// Receives what arrives on the mesh (data, abort, setup, control and heartbeat frames; hellos
// stay in the link). Called on io threads; must not block.
class MeshListener {
 public:
  virtual ~MeshListener() = default;
  virtual void OnMeshFrame(int peer, LinkFrame frame) = 0;
  virtual void OnLinkState(int peer, bool up) = 0;
};

struct LinkInfo {
  std::string peer_id;
  bool up = false;
  bool we_dial = false;
  bool linked = true;  // false: no link by design (MeshOptions::unlinked)
  double handshake_ms = 0;  // of the current (or last) link
  uint64_t links_established = 0;
  uint64_t bytes_sent = 0;      // current link
  uint64_t bytes_received = 0;  // current link
  std::string last_error;       // why the last link or attempt ended; empty while up
};

class PeerMesh {
 public:
  // Checks the options (ids valid and distinct, self not among the peers) and the credentials.
  static privauction::Result<std::unique_ptr<PeerMesh>> Create(
      boost::asio::io_context& io, const MeshOptions& options,
      std::shared_ptr<boost::asio::ssl::context> tls, std::shared_ptr<spdlog::logger> log);
  ~PeerMesh();  // Stop(); the io_context must still exist

  // Set before Listen; receives every frame and link change. The listener must outlive the
  // io_context's run (stop the io thread before destroying it); null detaches it.
  void SetListener(MeshListener* listener);
  // Binds and starts accepting. Errors name the address (e.g. already in use).
  privauction::Status Listen();
  uint16_t listen_port() const;
  // Changes where a peer is dialed (before StartDialing, e.g. ephemeral ports in tests).
  void SetPeerAddress(const std::string& id, const std::string& host, uint16_t port);
  // Starts dialing every peer this peer must dial.
  void StartDialing();

  int self_index() const { return self_index_; }
  int parties() const { return static_cast<int>(fleet_.size()); }
  const std::vector<std::string>& fleet() const { return fleet_; }  // sorted ids

  // Queues an encoded link frame for `peer`; false if its link is down or its queue is full.
  bool Send(int peer, std::shared_ptr<const Bytes> frame);
  // Up: the link is established and the listener has been told (OnLinkState(peer, true)).
  bool IsUp(int peer) const;
  // Closes the current link to `peer` with `reason` (logged); a dialer reconnects later.
  void Disconnect(int peer, const std::string& reason);
  // Whether this peer keeps a link with `peer` (false for MeshOptions::unlinked).
  bool Linked(int peer) const;
  // Waits until every link is up as IsUp says (unlinked peers aside); false if `deadline`
  // passes first.
  bool WaitAllUp(std::chrono::steady_clock::time_point deadline) const;
  std::vector<LinkInfo> Links() const;  // indexed by party; the self entry is empty
  // The (session, step) this party is at, sent in every heartbeat so that peers waiting for it
  // can tell "behind but moving" from "stuck" (TlsTransport keeps it current). Any thread.
  void SetLocalProgress(uint64_t session, uint64_t step);

  // Closes the listener and every link, stops reconnecting. Idempotent, any thread; does not
  // wait for the io_context.
  void Stop();

 private:
  class Impl;
  PeerMesh(std::shared_ptr<Impl> impl, std::vector<std::string> fleet, int self_index);
  std::shared_ptr<Impl> impl_;
  std::vector<std::string> fleet_;
  int self_index_;
};

// An io_context with its own thread, for tests, the simulator and small tools.
class IoThread {
 public:
  IoThread();
  ~IoThread();  // stops the context and joins
  boost::asio::io_context& io() { return io_; }
  void Stop();

 private:
  boost::asio::io_context io_;
  std::unique_ptr<boost::asio::executor_work_guard<boost::asio::io_context::executor_type>> work_;
  std::thread thread_;
};

}  // namespace privauctiond::net
