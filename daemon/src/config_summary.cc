#include "privauctiond/config_summary.h"

#include <vector>

#include "privauction/engine.h"

namespace privauctiond {
namespace {

std::string Join(const std::vector<std::string>& items, const char* sep) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : sep) + s;
  return out;
}

bool SamePeers(const std::vector<PeerEntry>& a, const std::vector<PeerEntry>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].id != b[i].id || a[i].role != b[i].role || a[i].host != b[i].host ||
        a[i].port != b[i].port) {
      return false;
    }
  }
  return true;
}

bool SameAuction(const AuctionConfig& a, const AuctionConfig& b) {
  return a.algorithm == b.algorithm && a.value_bits == b.value_bits &&
         a.value_range == b.value_range && a.kappa == b.kappa &&
         a.epsilon == b.epsilon && a.match == b.match && a.sz_trials == b.sz_trials &&
         a.max_iterations == b.max_iterations && a.fixed_iterations == b.fixed_iterations &&
         a.max_tasks == b.max_tasks && a.variants.relay == b.variants.relay &&
         a.variants.argmax == b.variants.argmax && a.variants.squares == b.variants.squares &&
         a.prf == b.prf && a.security == b.security &&
         a.link.rtt_ms == b.link.rtt_ms && a.link.mbit == b.link.mbit &&
         a.committee == b.committee && a.quorum == b.quorum && a.gather == b.gather &&
         a.committee_quorum == b.committee_quorum;
}

// Every [api] key: the server copies its configuration when it binds the socket.
bool SameApi(const ApiConfig& a, const ApiConfig& b) {
  return a.socket == b.socket && a.group == b.group && a.mode == b.mode &&
         a.max_request_bytes == b.max_request_bytes && a.max_clients == b.max_clients &&
         a.max_clients_per_uid == b.max_clients_per_uid && a.line_timeout == b.line_timeout &&
         a.idle_timeout == b.idle_timeout && a.refusal_log_interval == b.refusal_log_interval;
}

// The [timeouts] the mesh's links took at start (LinkTiming); the others reach the next auction.
bool SameLinkTimeouts(const TimeoutConfig& a, const TimeoutConfig& b) {
  return a.dead_after == b.dead_after && a.heartbeat == b.heartbeat &&
         a.handshake == b.handshake;
}

}  // namespace

std::string FleetList(const DaemonConfig& c) {
  std::vector<std::string> all = {c.self_id + " (" + PeerRoleName(c.role) + ")"};
  for (const PeerEntry& p : c.peers) all.push_back(p.id + " (" + PeerRoleName(p.role) + ")");
  return Join(all, ", ");
}

std::string RestartOnlyChanges(const DaemonConfig& a, const DaemonConfig& b) {
  std::vector<std::string> changed;
  if (a.self_id != b.self_id || a.role != b.role || a.listen_host != b.listen_host ||
      a.listen_port != b.listen_port) {
    changed.push_back("[peer]");
  }
  if (!SamePeers(a.peers, b.peers)) changed.push_back("[[peers]]");
  if (a.ca_path != b.ca_path || a.cert_path != b.cert_path || a.key_path != b.key_path) {
    changed.push_back("[tls]");
  }
  if (!SameApi(a.api, b.api)) changed.push_back("[api]");
  if (!SameAuction(a.auction, b.auction)) changed.push_back("[auction]");
  if (!SameLinkTimeouts(a.timeouts, b.timeouts)) {
    changed.push_back("[timeouts] dead_after_ms, heartbeat_ms, handshake_ms");
  }
  if (a.results.keep != b.results.keep || a.results.keep_count != b.results.keep_count) {
    changed.push_back("[results]");
  }
  return Join(changed, ", ");
}

std::string SecurityCostNote(const DaemonConfig& c) {
  if (c.auction.security != privauction::Security::kMalicious) return "";
  const bool committee = !c.auction.committee.empty();
  const int computing = committee ? static_cast<int>(c.auction.committee.size())
                                  : static_cast<int>(c.peers.size()) + 1;
  if (privauction::Engine::WouldUsePrss(privauction::EngineOptions{}, computing,
                                        (computing - 1) / 2)) {
    return "";
  }
  return "security = malicious with " + std::to_string(computing) + " computing peers" +
         (committee ? " (the committee)" : "") +
         ": past 12 there is no PRSS, so each comparison's mask is made of kappa + 1 = " +
         std::to_string(c.auction.kappa + 1) +
         " more verified random bits, about 4 to 5 times the bytes of semi-honest mode "
         "(doc/experiments.md); a committee of at most 12 members ([auction] committee) keeps "
         "PRSS at about twice the bytes";
}

}  // namespace privauctiond
