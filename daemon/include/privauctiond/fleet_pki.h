// The fleet's PKI: the product code behind `privauctionctl cert ...` and `fleet-init`, and the
// base of the tests' throwaway TestPki (which only adds test-only certificate shapes).
//
// A fleet has one CA (EC P-256, SHA-256, self-signed, CA:TRUE, keyCertSign+cRLSign). Every peer
// has its own EC P-256 key and a leaf certificate naming its peer id in a DNS subjectAltName,
// CA:FALSE, keyUsage digitalSignature, extendedKeyUsage serverAuth+clientAuth (the mesh's links
// are mutual TLS). A real fleet needs no shared secret directory: a robot makes its key and a
// certificate request (MakeCertificateRequest; the key never leaves the robot), the CA host
// signs the request (FleetCa::SignRequest), and only public files travel.
//
// Peer ids follow the mesh's one rule (privauctiond::net::ValidatePeerId): 1 to 63 characters of
// [a-z0-9.-], starting and ending with a letter or digit, no "..".
//
// Files: private keys are written with mode 0600 from the first byte on (a temporary file made
// by mkostemp, renamed or linked into place), public PEM files with exactly 0644, directories
// made here with 0700. A CA key or peer key is never silently replaced unless asked.
//
// Errors come back as Status, never as exceptions. Messages name what failed (a peer id, a path,
// an OpenSSL reason) and never contain key material. Every random value (keys, serials) comes
// from OpenSSL's CSPRNG.
//
// Threading: a FleetCa is immutable after construction, but OpenSSL does not promise that a key
// and certificate can be shared between threads: use one FleetCa from one thread at a time.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "privauction/status.h"

namespace privauctiond {

// A certificate and its private key, both PEM. key_pem is an unencrypted PKCS#8 private key:
// secret material that callers wipe (WipeSecret) when done with it.
struct PemCredential {
  std::string cert_pem;
  std::string key_pem;
};

// Overwrites s with zeros (OPENSSL_cleanse, never optimised away) and empties it.
void WipeSecret(std::string& s);

// Longest validity of a leaf, in days; the CA itself is valid this long.
inline constexpr int kMaxCertValidDays = 3650;

// What a leaf certificate says. The fleet's leaves are FleetLeafSpec(id, days); tests vary the
// other fields to make certificates the mesh must refuse (no SAN, expired, odd CN).
struct LeafSpec {
  std::string peer_id;             // must pass ValidatePeerId
  std::string common_name;         // subject CN; empty: peer_id; at most 64 bytes
  bool dns_san = true;             // subjectAltName DNS:<peer_id>; false: no SAN at all
  // With dns_san, more DNS entries after DNS:<peer_id>, byte for byte (tests: certificates
  // naming several peers, or odd bytes); the caller checks them.
  std::vector<std::string> extra_dns_names;
  int64_t not_before_s = -3600;    // validity window, in seconds from now
  int64_t not_after_s = 30 * 86400;
};

// A fleet leaf for peer_id: CN = SAN = peer_id, valid from an hour ago for valid_days days.
LeafSpec FleetLeafSpec(const std::string& peer_id, int valid_days);

// A peer's new key and its certificate signing request (PKCS#10, PEM, signed with that key,
// subject CN=<peer_id>, requesting subjectAltName DNS:<peer_id>).
struct CertificateRequest {
  std::string peer_id;
  std::string key_pem;  // secret: stays on the robot
  std::string csr_pem;
};

// A new EC P-256 key and a CSR for peer_id. InvalidArgument for a bad peer id.
privauction::Result<CertificateRequest> MakeCertificateRequest(const std::string& peer_id);

// The peer id a CSR asks for, after checking it: a well-formed PEM PKCS#10 request whose
// signature verifies with its own public key, a key of at least 112 bits of security (EC P-256:
// 128), exactly one subjectAltName entry, a DNS name that is a valid peer id, and no subject CN
// other than that id. InvalidArgument, naming the check that failed, otherwise.
privauction::Result<std::string> CheckCertificateRequest(const std::string& csr_pem);

class FleetCa {
 public:
  // A fresh CA: EC P-256 key, subject CN=name, random 128-bit serial, basicConstraints critical
  // CA:TRUE, keyUsage critical keyCertSign,cRLSign, subjectKeyIdentifier, valid from an hour ago
  // for kMaxCertValidDays days. InvalidArgument for an empty name or one over 64 bytes.
  static privauction::Result<FleetCa> Create(const std::string& name);
  // A CA from its PEM certificate and key. InvalidArgument if either does not parse, the
  // certificate is not a CA, or the key does not match it.
  static privauction::Result<FleetCa> FromPem(const std::string& cert_pem,
                                              const std::string& key_pem);
  // Reads dir/ca.pem and dir/ca.key (the layout Save writes). FailedPrecondition if ca.key is
  // accessible to group or others (chmod 600 it); errors name the path.
  static privauction::Result<FleetCa> Load(const std::string& dir);

  FleetCa(FleetCa&& other) noexcept;
  FleetCa& operator=(FleetCa&& other) noexcept;
  FleetCa(const FleetCa&) = delete;
  FleetCa& operator=(const FleetCa&) = delete;
  ~FleetCa();

  // The CA certificate, PEM (public: every peer's trust store). Empty on a moved-from FleetCa.
  const std::string& cert_pem() const;

  // Writes dir/ca.pem (0644) and dir/ca.key (0600), creating dir with 0700 if missing.
  // AlreadyExists-like FailedPrecondition if dir/ca.key exists: a CA key is never replaced.
  privauction::Status Save(const std::string& dir) const;

  // A new EC P-256 key and a leaf for it, as spec says, signed with SHA-256: random 128-bit
  // serial, basicConstraints critical CA:FALSE, keyUsage critical digitalSignature,
  // extendedKeyUsage serverAuth,clientAuth, subjectKeyIdentifier, authorityKeyIdentifier (the
  // CA's key id). InvalidArgument for a bad peer id, CN or window; FailedPrecondition on a
  // moved-from FleetCa; Internal if OpenSSL fails.
  privauction::Result<PemCredential> Issue(const LeafSpec& spec) const;

  // Checks csr_pem (CheckCertificateRequest) and issues FleetLeafSpec(id, valid_days) for the
  // request's public key. Nothing else of the request is copied (no extension it asks for).
  // If expected_id is not empty, the request must name exactly that id. Returns the leaf PEM;
  // *peer_id (if given) gets the id it names.
  privauction::Result<std::string> SignRequest(const std::string& csr_pem, int valid_days,
                                               const std::string& expected_id = "",
                                               std::string* peer_id = nullptr) const;

 private:
  struct Impl;  // the CA's OpenSSL key and certificate, and its PEM; defined in fleet_pki.cc
  explicit FleetCa(std::unique_ptr<Impl> impl);

  std::unique_ptr<Impl> impl_;
};

// Files.
enum class FileSecrecy {
  kPublic,  // mode 0644
  kSecret,  // mode 0600 from creation on
};
enum class Replace { kYes, kNo };

// Creates dir with mode 0700 if it is missing (its parent must exist); an existing directory
// keeps its mode. FailedPrecondition if dir exists and is not a directory; Internal (naming the
// path) for a file-system error.
privauction::Status EnsurePrivateDirectory(const std::string& dir);

// Writes content to path through a temporary file in the same directory, then renames it into
// place (Replace::kYes: replaces any file or symlink of that name) or links it (Replace::kNo:
// FailedPrecondition "... exists" if path exists, decided atomically). A failure leaves path as
// it was and no temporary file behind. Errors name the path.
privauction::Status WritePemFile(const std::string& path, const std::string& content,
                                 FileSecrecy secrecy, Replace replace = Replace::kYes);

}  // namespace privauctiond
