// fleet-init: a whole test fleet on one host, for demos and tests. One CA (kept, key 0600, so
// more peers can be signed later with `privauctionctl cert sign --ca DIR/ca`), and per peer a
// directory holding exactly what one robot's /etc/privauctiond/ would hold:
//
//   DIR/ca/ca.pem, DIR/ca/ca.key             the fleet CA (directory 0700, key 0600)
//   DIR/<id>/ca.pem                          the CA certificate (0644)
//   DIR/<id>/<id>.pem, DIR/<id>/<id>.key     the peer's certificate (0644) and key (0600)
//   DIR/<id>/privauctiond.conf               its configuration, in etc/privauctiond.conf's layout
//   DIR/<id>/api.sock                        its API socket (made by the daemon)
//
// Peers: robots robot-01, robot-02, ..., then helpers helper-01, ...; peer k (0-based, in that
// order) listens on host:base_port+k. A fleet of fewer than 3 peers is refused: its threshold
// t = floor((N-1)/2) would be 0, i.e. no privacy. With a committee of C (3 <= C <= peers) the
// same holds for the committee.
//
// Errors: InvalidArgument for options out of range, FailedPrecondition if DIR exists and is
// not empty (an existing fleet is never overwritten); file-system errors name the path. Paths
// written into configs are absolute.
#pragma once

#include <string>
#include <vector>

#include "privauction/status.h"

namespace privauctiond::ctl {

struct FleetInitOptions {
  std::string dir;
  int robots = 0;
  int helpers = 0;
  int base_port = 7300;
  std::string host = "127.0.0.1";
  int valid_days = 365;
  std::string log_level = "info";
  // Committee mode: C > 0 writes [auction] committee = the helpers, then robot-01, robot-02,
  // ... up to C peers in all (helpers first: they have no row, so they are the natural hosts).
  int committee = 0;
};

struct FleetPeer {
  std::string id;
  std::string role;    // robot | helper
  std::string dir;     // DIR/<id>
  std::string config;  // DIR/<id>/privauctiond.conf
  std::string socket;  // DIR/<id>/api.sock
  std::string listen;  // host:port
  bool committee = false;  // a committee member (FleetInitOptions::committee)
};

// The fleet's peers and paths, without touching the disk (DIR made absolute). Checks the sizes,
// ports and socket path lengths.
privauction::Result<std::vector<FleetPeer>> PlanFleet(const FleetInitOptions& options);

// The configuration text of `self` in a fleet of `fleet` (self included).
std::string FleetConfigText(const FleetPeer& self, const std::vector<FleetPeer>& fleet,
                            const FleetInitOptions& options);

// Plans the fleet and writes every file. On a failure part of the fleet may be written.
privauction::Result<std::vector<FleetPeer>> InitFleet(const FleetInitOptions& options);

// A TOML basic string: quoted, with '"', '\' and control characters escaped.
std::string TomlQuote(const std::string& s);

}  // namespace privauctiond::ctl
