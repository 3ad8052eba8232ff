// DaemonConfig: what one privauctiond reads from /etc/privauctiond/privauctiond.conf (TOML,
// parsed with toml++). Every key, its default and its meaning are in etc/privauctiond.conf and
// doc/daemon.md; this header is the in-memory form.
//
// The fleet: this peer plus `peers` (every other registered peer, each with its role). All
// daemons of a fleet must list the same fleet and the same [auction] section; session set-up
// refuses an auction whose parameters differ and names the field.
//
// Errors: LoadConfig/ParseConfig return InvalidArgument with "FILE:LINE: key: why" for a syntax
// error, an unknown key, a missing required key, a wrong type or a value out of range. No
// configuration can reach a test hook of the core (AuctionParams::test_hooks,
// ClusterOptions::test_hooks): AuctionParamsFor never sets them.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "privauction/auction.h"
#include "privauction/cost_model.h"
#include "privauction/link_model.h"
#include "privauction/random.h"
#include "privauction/status.h"

namespace privauctiond {

enum class PeerRole { kRobot, kHelper };
const char* PeerRoleName(PeerRole role);  // "robot" | "helper"

struct PeerEntry {
  std::string id;  // the mesh's peer-id rule (privauctiond::net::ValidatePeerId)
  PeerRole role = PeerRole::kRobot;
  std::string host;  // [peers] address = "host:port"
  uint16_t port = 0;
};

enum class ValueRange { kDerived, kCeiling };

// [auction]: fixed fleet-wide, part of every session set-up proposal.
// A fleet has at most this many peers (Shamir over at most 64 parties; the participants of a
// start travel as a 64-bit set).
inline constexpr int kMaxFleetPeers = 64;

struct AuctionConfig {
  privauction::AuctionAlgorithm algorithm = privauction::AuctionAlgorithm::kBertsekas;
  int value_bits = 16;  // ell: a valuation is an integer in [-2^(ell-1), 2^(ell-1))
  // The range of a submit that names none: derived on shares from the values (revealing only
  // that bit length, doc/threat-model.md, "The value range"), or value_bits itself.
  ValueRange value_range = ValueRange::kDerived;
  int kappa = 65;       // statistical security of masked openings; >= 40 (doc/threat-model.md)
  int64_t epsilon = 1;  // paper: the increment replacing a gap <= 1
  privauction::MatchTest match = privauction::MatchTest::kExact;  // paper
  int sz_trials = 1;                                               // paper, schwartz-zippel
  int max_iterations = 10000;
  int fixed_iterations = 0;  // > 0: fixed-iteration mode (the iteration count leaks nothing)
  int max_tasks = 64;        // longest task list a submit may carry
  // bertsekas: the protocol variants (doc/protocols.md, "Choosing variants"): each fixed, or
  // chosen by the cost model from the shape and this link (the fleet's channel).
  privauction::VariantRequest variants;
  // The cipher of the PRFs and of each daemon's DRBG (doc/protocols.md, "The PRF"): "chacha20"
  // (the default: the robots' CPUs, a Raspberry Pi 4 or Zero 2 W, have no AES instructions) or
  // "aes" (AES-128; a few per cent faster where every robot has them). In the session proposal
  // (`param.prf`): every daemon must set the same.
  privauction::PrfKind prf = privauction::PrfKind::kChaCha20;
  // Which corrupted peers the auction withstands (doc/threat-model.md, "Malicious security"):
  // "semi-honest" (the default), or "malicious": security with abort against a minority that
  // deviates from the protocol, at about twice the bytes; every relay, algorithm, match test,
  // randomness (PRSS up to 12 computing peers, interactive past that) and committee mode. In
  // the session proposal (`param.security`): fleet-wide.
  privauction::Security security = privauction::Security::kSemiHonest;
  privauction::LinkModel link;
  // Committee mode (doc/daemon.md, "Committee mode"): the peer ids (this one or [[peers]],
  // robots and/or helpers, at least 3) that compute; the robots outside only deal their rows to
  // them and receive their own tasks, and keep links to them alone. Empty: every peer computes.
  std::vector<std::string> committee;
  // Participants (doc/daemon.md, "Participants"): an auction runs among the robots ready for
  // it and linked, with the linked helpers, when at least `quorum` robots take part (0: a
  // strict majority of the registered robots; never less than that, so two halves of a split
  // fleet cannot both run one id). Committee mode: every member must take part instead, and
  // clients may be any number. The start waits up to gather_ms after the id is first seen for
  // every registered robot, then starts with those present.
  int quorum = 0;
  std::chrono::milliseconds gather{3000};
  // Committee mode: the members an auction needs (0: every member). A committee may list more
  // members than it needs, so that it still computes with one off; never less than a strict
  // majority of the members, nor less than 3.
  int committee_quorum = 0;
};

// The robots an auction of this fleet needs: [auction] quorum, or a strict majority of the
// registered robots.
int QuorumOf(const AuctionConfig& a, int registered_robots);
// Committee mode: the members an auction needs ([auction] committee_quorum, or every member).
int CommitteeQuorumOf(const AuctionConfig& a);

// [timeouts]
struct TimeoutConfig {
  std::chrono::seconds submit{600};  // a submission waits this long for the other robots
  // Failure detection (doc/threat-model.md, "Failures"): a link silent for dead_after is down
  // (its peer dead); a live peer stuck at one step for `progress` is cut off; `receive` is only
  // the outer ceiling on one wait.
  std::chrono::milliseconds receive{3600000};
  std::chrono::milliseconds progress{300000};
  std::chrono::milliseconds dead_after{10000};
  std::chrono::milliseconds heartbeat{1000};
  std::chrono::milliseconds handshake{5000};  // doc/threat-model.md, "Handshake slots"
  std::chrono::milliseconds setup{30000};  // session set-up exchange
};

// [api]
struct ApiConfig {
  std::string socket = "/run/privauctiond/api.sock";
  std::string group;  // empty: the daemon's own group
  uint32_t mode = 0660;
  size_t max_request_bytes = 65536;  // one request line, newline included
  int max_clients = 64;              // connections at once; more are refused with an error
  // Connections of one client uid (SO_PEERCRED) at once, so that one user's connections
  // cannot take every slot; 0: max_clients / 2 (at least 1). Never more than max_clients.
  int max_clients_per_uid = 0;
  // A request line must be complete (its newline read) this long after its first byte.
  std::chrono::milliseconds line_timeout{5000};
  // A connection with no request in progress and no held result is closed after this long
  // without a request or an answer sent.
  std::chrono::milliseconds idle_timeout{60000};
  // Refused connections (busy, per-uid cap) are logged at most once per interval; the line
  // after one counts those left out.
  std::chrono::milliseconds refusal_log_interval{10000};

  int PerUidCap() const;  // max_clients_per_uid resolved: in [1, max_clients]
};

// [results]
struct ResultsConfig {
  std::chrono::seconds keep{3600};  // a finished auction's result is kept this long ...
  int keep_count = 256;             // ... and at most this many results (oldest dropped)
};

struct DaemonConfig {
  std::string path;  // the file it was read from (for messages)
  std::string self_id;
  PeerRole role = PeerRole::kRobot;
  std::string listen_host = "0.0.0.0";
  uint16_t listen_port = 7300;
  std::vector<PeerEntry> peers;  // every other registered peer
  std::string ca_path, cert_path, key_path;
  ApiConfig api;
  AuctionConfig auction;
  TimeoutConfig timeouts;
  ResultsConfig results;
  std::string log_level = "info";  // trace | debug | info | warn | error
};

// Reads and validates `path`.
privauction::Result<DaemonConfig> LoadConfig(const std::string& path);
// The same from text; `path` is only used in messages.
privauction::Result<DaemonConfig> ParseConfig(std::string_view text, const std::string& path);

// Committee mode: the peers this one keeps no link with (a client: every other client; a
// member, or without a committee: none).
std::vector<std::string> UnlinkedPeers(const DaemonConfig& c);

// The core's parameters for an auction of this fleet (no test hook is ever set).
privauction::AuctionParams AuctionParamsFor(const AuctionConfig& c);

}  // namespace privauctiond
