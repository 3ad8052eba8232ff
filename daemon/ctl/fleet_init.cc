#include "fleet_init.h"

#include <sys/un.h>

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "privauctiond/fleet_pki.h"

namespace privauctiond::ctl {
namespace {

using privauction::Result;
using privauction::Status;

constexpr int kMaxRobots = 256;
constexpr int kMaxHelpers = 64;
constexpr int kMinFleet = 3;  // t = floor((N-1)/2) >= 1

std::string PeerId(const char* prefix, int number) {
  char id[32];
  std::snprintf(id, sizeof(id), "%s-%02d", prefix, number);
  return id;
}

// DIR must not exist or be an empty directory; its parent must exist.
Status CheckFleetDir(const std::string& dir) {
  std::error_code ec;
  const auto st = std::filesystem::status(dir, ec);
  if (ec || !std::filesystem::exists(st)) {
    const std::filesystem::path parent = std::filesystem::path(dir).parent_path();
    if (!std::filesystem::is_directory(parent, ec)) {
      return Status::FailedPrecondition("the parent of " + dir + " does not exist");
    }
    return Status::Ok();
  }
  if (!std::filesystem::is_directory(st)) {
    return Status::FailedPrecondition(dir + " exists and is not a directory");
  }
  if (!std::filesystem::is_empty(dir, ec) || ec) {
    return Status::FailedPrecondition(dir +
                                      " is not empty; give a new directory (an existing fleet is "
                                      "never overwritten)");
  }
  return Status::Ok();
}

Status WritePeer(const FleetPeer& peer, const std::vector<FleetPeer>& fleet, const FleetCa& ca,
                 const FleetInitOptions& options) {
  PA_RETURN_IF_ERROR(EnsurePrivateDirectory(peer.dir));
  PA_ASSIGN_OR_RETURN(PemCredential cred, ca.Issue(FleetLeafSpec(peer.id, options.valid_days)));
  const std::string base = peer.dir + "/" + peer.id;
  Status s = WritePemFile(base + ".key", cred.key_pem, FileSecrecy::kSecret, Replace::kNo);
  WipeSecret(cred.key_pem);
  PA_RETURN_IF_ERROR(s);
  PA_RETURN_IF_ERROR(WritePemFile(base + ".pem", cred.cert_pem, FileSecrecy::kPublic));
  PA_RETURN_IF_ERROR(WritePemFile(peer.dir + "/ca.pem", ca.cert_pem(), FileSecrecy::kPublic));
  return WritePemFile(peer.config, FleetConfigText(peer, fleet, options), FileSecrecy::kPublic);
}

}  // namespace

std::string TomlQuote(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      char esc[8];
      std::snprintf(esc, sizeof(esc), "\\u%04x", static_cast<unsigned>(c));
      out += esc;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

Result<std::vector<FleetPeer>> PlanFleet(const FleetInitOptions& o) {
  if (o.dir.empty()) return Status::InvalidArgument("--dir is empty");
  if (o.robots < 1 || o.robots > kMaxRobots) {
    return Status::InvalidArgument("--robots must be 1 to 256");
  }
  if (o.helpers < 0 || o.helpers > kMaxHelpers) {
    return Status::InvalidArgument("--helpers must be 0 to 64");
  }
  const int n = o.robots + o.helpers;
  if (n < kMinFleet) {
    return Status::InvalidArgument(
        "" + std::to_string(n) + " peers give threshold t = 0, i.e. no privacy: a "
        "fleet needs at least 3 peers (add a helper: --helpers " + std::to_string(kMinFleet - o.robots) + ")");
  }
  if (o.base_port < 1 || o.base_port + n - 1 > 65535) {
    return Status::InvalidArgument("ports " + std::to_string(o.base_port) + " to " +
                                   std::to_string(o.base_port + n - 1) +
                                   " do not fit 1 to 65535");
  }
  std::error_code ec;
  std::filesystem::path dir_path = std::filesystem::absolute(o.dir, ec).lexically_normal();
  if (ec) return Status::InvalidArgument("cannot resolve " + o.dir);
  if (!dir_path.has_filename()) dir_path = dir_path.parent_path();  // "DIR/" -> "DIR"
  const std::string dir = dir_path.string();
  std::vector<FleetPeer> peers;
  for (int k = 0; k < n; ++k) {
    FleetPeer p;
    const bool robot = k < o.robots;
    p.id = robot ? PeerId("robot", k + 1) : PeerId("helper", k - o.robots + 1);
    p.role = robot ? "robot" : "helper";
    p.dir = dir + "/" + p.id;
    p.config = p.dir + "/privauctiond.conf";
    p.socket = p.dir + "/api.sock";
    p.listen = o.host + ":" + std::to_string(o.base_port + k);
    if (p.socket.size() >= sizeof(sockaddr_un::sun_path)) {
      return Status::InvalidArgument("the socket path " + p.socket + " is longer than "
                                     "the 107 bytes a Unix socket allows; use a shorter --dir");
    }
    peers.push_back(std::move(p));
  }
  if (o.committee != 0) {
    if (o.committee < 3 || o.committee > n) {
      return Status::InvalidArgument("--committee must be between 3 and the fleet's " +
                                     std::to_string(n) + " peers, got " +
                                     std::to_string(o.committee));
    }
    int left = o.committee;
    for (int k = o.robots; k < n && left > 0; ++k, --left) peers[k].committee = true;
    for (int k = 0; k < o.robots && left > 0; ++k, --left) peers[k].committee = true;
  }
  return peers;
}

std::string FleetConfigText(const FleetPeer& self, const std::vector<FleetPeer>& fleet,
                            const FleetInitOptions& o) {
  std::ostringstream out;
  out << "# privauctiond.conf of " << self.id << ", one peer of a " << fleet.size()
      << "-peer test fleet on " << o.host << ",\n"
      << "# written by privauctionctl fleet-init. Every key and its default: "
         "privauctiond.conf(5)\n"
      << "# (etc/privauctiond.conf).\n\n"
      << "[peer]\n"
      << "id = " << TomlQuote(self.id) << "\n"
      << "role = " << TomlQuote(self.role) << "\n"
      << "listen = " << TomlQuote(self.listen) << "\n\n"
      << "[tls]\n"
      << "ca = " << TomlQuote(self.dir + "/ca.pem") << "\n"
      << "certificate = " << TomlQuote(self.dir + "/" + self.id + ".pem") << "\n"
      << "key = " << TomlQuote(self.dir + "/" + self.id + ".key") << "\n";
  for (const FleetPeer& p : fleet) {
    if (p.id == self.id) continue;
    out << "\n[[peers]]\n"
        << "id = " << TomlQuote(p.id) << "\n"
        << "role = " << TomlQuote(p.role) << "\n"
        << "address = " << TomlQuote(p.listen) << "\n";
  }
  out << "\n[api]\n"
      << "socket = " << TomlQuote(self.socket) << "\n\n";
  if (o.committee > 0) {
    out << "[auction]\n"
        << "# Committee mode: these peers compute; the other robots only deal their rows to\n"
        << "# them and receive their own tasks (doc/daemon.md, \"Committee mode\").\n"
        << "committee = [";
    bool first = true;
    for (const FleetPeer& p : fleet) {
      if (!p.committee) continue;
      out << (first ? "" : ", ") << TomlQuote(p.id);
      first = false;
    }
    out << "]\n\n";
  }
  out
      << "[log]\n"
      << "level = " << TomlQuote(o.log_level) << "\n";
  return out.str();
}

Result<std::vector<FleetPeer>> InitFleet(const FleetInitOptions& options) {
  PA_ASSIGN_OR_RETURN(std::vector<FleetPeer> peers, PlanFleet(options));
  const std::string dir = std::filesystem::path(peers.front().dir).parent_path().string();
  PA_RETURN_IF_ERROR(CheckFleetDir(dir));
  PA_RETURN_IF_ERROR(EnsurePrivateDirectory(dir));
  PA_ASSIGN_OR_RETURN(FleetCa ca, FleetCa::Create("privauctiond test fleet CA"));
  PA_RETURN_IF_ERROR(ca.Save(dir + "/ca"));
  for (const FleetPeer& peer : peers) PA_RETURN_IF_ERROR(WritePeer(peer, peers, ca, options));
  return peers;
}

}  // namespace privauctiond::ctl
