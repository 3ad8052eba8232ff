// TLS policy of the peer mesh: TLS 1.3 only, mutual authentication against the fleet CA, and
// peer identity taken from the certificate.
//
// Identity rule: a peer's id is a subjectAltName dNSName entry of its certificate, compared
// exactly: byte for byte (so DNS:ROBOT-02 or DNS:robot-02. does not name robot-02), no
// wildcards. The subject CN is never consulted, so a
// certificate without a matching DNS SAN is refused even if its CN is right. Peer ids are
// therefore DNS-name-like: 1..63 characters of [a-z0-9.-], starting and ending with a letter or
// digit, no "..".
//
// Threat model: the fleet CA is trusted to issue one certificate per robot with its id; anyone
// without such a certificate (or with another fleet's) cannot join or impersonate a peer.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <boost/asio/ssl/context.hpp>
#include <openssl/x509.h>

#include "privauction/status.h"

namespace privauctiond::net {

struct TlsCredentials {
  std::string ca_pem;    // the fleet CA certificate(s)
  std::string cert_pem;  // this peer's certificate (chain), naming its id in a DNS SAN
  std::string key_pem;   // this peer's private key
};

// InvalidArgument unless `id` is a valid peer id (see above); the message says why.
privauction::Status ValidatePeerId(const std::string& id);

// A context for both directions: TLS 1.3 only, peer certificate required and verified against
// the CA, our certificate and key loaded and checked against each other. Errors name the part
// that failed (CA, certificate, key) and never include key material.
privauction::Result<std::shared_ptr<boost::asio::ssl::context>> MakeMeshTlsContext(
    const TlsCredentials& credentials);

// The DNS SAN entries of `cert` (empty when it has none).
std::vector<std::string> CertificateDnsNames(X509* cert);
// True when `cert` names `peer_id` in a DNS SAN (byte for byte, no wildcards, CN ignored).
bool CertificateNamesPeer(X509* cert, const std::string& peer_id);
// The indices of the `fleet` ids (this peer's included) that `cert` names, increasing. A
// certificate identifies a peer only when this is exactly one index: one that names two fleet
// peers, or this peer and another, is refused on both sides of a link.
std::vector<int> FleetPeersNamed(X509* cert, const std::vector<std::string>& fleet);

// `text` safe for one log line: printable ASCII is kept, every other byte and the backslash
// become \xNN, so a certificate cannot forge log lines or terminal escapes.
std::string EscapeForLog(std::string_view text);
// The certificate's DNS names for a log line or error message: escaped, comma-separated, at
// most 8 names of at most 64 bytes each ("..." marks a cut), or "none".
std::string DescribeDnsNames(X509* cert);

// Reads a whole file of at most 16 MiB (for PEM paths from the configuration); errors name the
// path and why ("cannot read PATH: No such file or directory"). Read with read(2) into the
// returned buffer itself: no stream or intermediate buffer keeps a copy (each one outgrown is
// wiped), so for a private key the caller's wipe of the result (OPENSSL_cleanse) is the last copy.
// On error nothing read is left behind.
privauction::Result<std::string> ReadTextFile(const std::string& path);

}  // namespace privauctiond::net
