// TestPki: throwaway certificates for tests and the simulator; a production fleet uses
// privauctionctl (the product PKI, privauctiond/fleet_pki.h). TestPki is a thin wrapper over
// that product code (FleetCa): it adds only test-only certificate shapes (expired, no SAN,
// another CN) and an in-memory CA that is never written.
//
// Create() makes a fresh self-signed CA (EC P-256, SHA-256); Issue() signs a leaf for one peer
// id that can serve and connect over mutual TLS (subjectAltName DNS:<peer id>, extended key
// usage serverAuth and clientAuth). Private keys, the CA's included, live only in memory:
// nothing is written to disk unless WriteFleet is called, which writes each leaf key to a file
// of mode 0600. The CA key is never written or returned; a fleet that needs more leaves later
// must keep the TestPki alive (or make a new fleet).
//
// Errors come back as Status, never as exceptions. Messages name what failed (a peer id, a
// path, an OpenSSL reason) and never contain key material.
//
// Peer ids are used as DNS names and as file names; they follow the one peer-id rule of the mesh
// (privauctiond::net::ValidatePeerId in tls_identity.h): 1 to 63 characters of [a-z0-9.-],
// starting and ending with a letter or digit, no "..".
//
// Thread affinity: Issue and WriteFleet do not modify the TestPki, but OpenSSL does not promise
// that a key and certificate can be shared between threads, so use one TestPki from one thread
// at a time.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "privauction/status.h"
#include "privauctiond/fleet_pki.h"

namespace privauction::testkit {

// A certificate and its private key, both PEM (key_pem is secret: wipe it when done).
using privauctiond::PemCredential;

struct IssueOptions {
  std::string common_name;  // empty: the peer id; at most 64 bytes
  bool dns_san = true;      // put subjectAltName DNS:<peer id>; false: no SAN at all
  int valid_days = 30;      // 1 to 3650, counted from now; ignored when `expired`
  bool expired = false;     // notBefore = now-2d, notAfter = now-1d
  bool not_yet_valid = false;  // notBefore = now+1d, notAfter = now+2d (a clock behind)
  // More subjectAltName DNS entries after DNS:<peer id> (with dns_san), taken byte for byte (no
  // peer-id rule: tests use them for certificates naming several peers or odd bytes). Each is
  // 1 to 253 bytes of 7-bit ASCII (an IA5String).
  std::vector<std::string> extra_dns_names;
};

class TestPki {
 public:
  // Longest validity Issue accepts, in days; the CA itself is valid this long.
  static constexpr int kMaxValidDays = privauctiond::kMaxCertValidDays;

  // A fresh self-signed CA: EC P-256 key, SHA-256 signature, subject CN=ca_name, a random
  // 128-bit serial, basicConstraints critical CA:TRUE, keyUsage critical keyCertSign,cRLSign,
  // a subjectKeyIdentifier, valid from an hour ago for kMaxValidDays days.
  // InvalidArgument if ca_name is empty or longer than 64 bytes; Internal if OpenSSL fails.
  static privauction::Result<TestPki> Create(const std::string& ca_name);

  TestPki(TestPki&& other) noexcept;
  TestPki& operator=(TestPki&& other) noexcept;
  TestPki(const TestPki&) = delete;
  TestPki& operator=(const TestPki&) = delete;
  ~TestPki();

  // The CA certificate, PEM, to put in a trust store. Empty on a moved-from TestPki.
  const std::string& ca_cert_pem() const;

  // A leaf for peer_id, signed by the CA with SHA-256: a new EC P-256 key, subject
  // CN=opts.common_name (or peer_id), subjectAltName DNS:peer_id (unless !opts.dns_san) and
  // DNS:<each of opts.extra_dns_names>,
  // basicConstraints critical CA:FALSE, keyUsage critical digitalSignature, extendedKeyUsage
  // serverAuth,clientAuth, subjectKeyIdentifier and authorityKeyIdentifier (the CA's key id),
  // a random 128-bit serial, notBefore an hour ago and notAfter opts.valid_days from now (or
  // the expired window of IssueOptions::expired).
  // InvalidArgument for a bad peer id, common name or valid_days; FailedPrecondition on a
  // moved-from TestPki; Internal if OpenSSL fails.
  privauction::Result<PemCredential> Issue(const std::string& peer_id,
                                           const IssueOptions& opts = {}) const;

  // Issues a leaf (default IssueOptions) for each of peer_ids and writes <dir>/ca.pem (0644),
  // <dir>/<id>.pem (0644) and <dir>/<id>.key (0600: created with that mode, never wider).
  // Creates dir with mode 0700 if it is missing (its parent must exist); an existing dir keeps
  // its mode. Each file is written to a temporary name in dir and renamed into place, so it
  // replaces any earlier file (or symlink) of that name. All leaves are issued before any file
  // is written; a failure while writing can leave some files written.
  // InvalidArgument for an empty dir, a bad or duplicate peer id, or the id "ca" (it would
  // collide with ca.pem); FailedPrecondition if dir is not a directory or on a moved-from
  // TestPki; Internal for a file system or OpenSSL failure (the message names the path).
  privauction::Status WriteFleet(const std::string& dir,
                                 const std::vector<std::string>& peer_ids) const;

 private:
  explicit TestPki(privauctiond::FleetCa ca);

  privauctiond::FleetCa ca_;  // empty when moved from
};

}  // namespace privauction::testkit
