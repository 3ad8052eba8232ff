// DaemonConfig from TOML (config.h). toml++ is an adapter edge: its exceptions end here.
//
// Every problem found is collected (not only the first), one "FILE:LINE: key: why" per line of
// the returned message, so an operator fixes a file in one pass. A key whose table is missing
// has no line to point at and reads "FILE: key: why".
#include "privauctiond/config.h"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include <toml++/toml.h>

#include "privauction/engine.h"
#include "privauctiond/net/tls_identity.h"

namespace privauctiond {

using privauction::Result;
using privauction::Status;

const char* PeerRoleName(PeerRole role) {
  switch (role) {
    case PeerRole::kRobot: return "robot";
    case PeerRole::kHelper: return "helper";
  }
  return "robot";
}

namespace {

// Collects errors, each bound to the file and the line of the node it is about.
class Errors {
 public:
  explicit Errors(std::string path) : path_(std::move(path)) {}

  void Add(const toml::source_region& where, const std::string& key, const std::string& why) {
    std::string line = path_;
    if (where.begin.line > 0) line += ":" + std::to_string(where.begin.line);
    list_.push_back(line + ": " + key + ": " + why);
  }
  bool empty() const { return list_.empty(); }
  Status ToStatus() const {
    std::string m;
    for (const auto& e : list_) m += (m.empty() ? "" : "\n") + e;
    return Status::InvalidArgument(m);
  }

 private:
  std::string path_;
  std::vector<std::string> list_;
};

// One table of the file: typed getters that record errors and remember which keys were read,
// so that Finish() can name every unknown key. `prefix` names the table in messages
// ("peer", "peers[2]"). A missing table behaves as an empty one.
std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

class Section {
 public:
  Section(const toml::table* table, std::string prefix, Errors& errors)
      : table_(table), prefix_(std::move(prefix)), errors_(errors) {}

  std::string Key(const std::string& key) const { return prefix_ + "." + key; }
  toml::source_region Where() const { return table_ ? table_->source() : toml::source_region{}; }

  // The node of `key`, or null (recorded as read either way).
  const toml::node* Get(const std::string& key, bool required) {
    read_.insert(key);
    const toml::node* n = table_ ? table_->get(key) : nullptr;
    if (n == nullptr && required) errors_.Add(Where(), Key(key), "required");
    return n;
  }

  std::optional<std::string> String(const std::string& key, bool required = false) {
    const toml::node* n = Get(key, required);
    if (n == nullptr) return std::nullopt;
    if (!n->is_string()) return Bad(*n, key, "must be a string");
    return std::string(n->as_string()->get());
  }

  // An integer in [lo, hi].
  std::optional<int64_t> Int(const std::string& key, int64_t lo, int64_t hi) {
    const toml::node* n = Get(key, false);
    if (n == nullptr) return std::nullopt;
    if (!n->is_integer()) return Bad(*n, key, "must be an integer");
    const int64_t v = n->as_integer()->get();
    if (v < lo || v > hi) {
      return Bad(*n, key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                              "], got " + std::to_string(v));
    }
    return v;
  }

  // A number (integer or float) in [lo, hi].
  std::optional<double> Number(const std::string& key, double lo, double hi) {
    const toml::node* n = Get(key, false);
    if (n == nullptr) return std::nullopt;
    if (!n->is_number()) return Bad(*n, key, "must be a number");
    const double v = n->is_integer() ? static_cast<double>(n->as_integer()->get())
                                     : n->as_floating_point()->get();
    if (!(v >= lo && v <= hi)) {
      return Bad(*n, key, "must be in [" + FormatNumber(lo) + ", " + FormatNumber(hi) + "], got " +
                              FormatNumber(v));
    }
    return v;
  }

  // One of `choices` (by name).
  template <typename E>
  std::optional<E> Enum(const std::string& key, const std::vector<std::pair<std::string, E>>& choices) {
    const toml::node* n = Get(key, false);
    if (n == nullptr) return std::nullopt;
    std::string names;
    for (const auto& [name, value] : choices) names += (names.empty() ? "" : " | ") + name;
    if (!n->is_string()) return Bad(*n, key, "must be a string: " + names);
    const std::string s(n->as_string()->get());
    for (const auto& [name, value] : choices) {
      if (s == name) return value;
    }
    return Bad(*n, key, "must be one of " + names + ", got \"" + s + "\"");
  }

  // Records an error at `node`; returns nullopt for the getters' convenience.
  std::nullopt_t Bad(const toml::node& node, const std::string& key, const std::string& why) {
    errors_.Add(node.source(), Key(key), why);
    return std::nullopt;
  }

  // Every key of the table that no getter asked for is an error.
  void Finish() {
    if (table_ == nullptr) return;
    for (const auto& [key, node] : *table_) {
      const std::string k(key.str());
      if (read_.count(k) == 0) errors_.Add(key.source(), Key(k), "unknown key");
    }
  }

 private:
  const toml::table* table_;
  std::string prefix_;
  Errors& errors_;
  std::set<std::string> read_;
};

// "host:port" or "[v6]:port"; nullopt and a reason on error.
std::optional<std::pair<std::string, uint16_t>> ParseHostPort(const std::string& s,
                                                              std::string* why) {
  const size_t colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size()) {
    *why = "must be \"host:port\", got \"" + s + "\"";
    return std::nullopt;
  }
  std::string host = s.substr(0, colon);
  const std::string port_text = s.substr(colon + 1);
  if (host.front() == '[') {
    if (host.size() < 3 || host.back() != ']' ||
        host.find_first_not_of("0123456789abcdefABCDEF:.", 1) != host.size() - 1) {
      *why = "an IPv6 host must be written [address], got \"" + host + "\"";
      return std::nullopt;
    }
    host = host.substr(1, host.size() - 2);
  } else if (host.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                    "0123456789.-_") != std::string::npos) {
    *why = "host \"" + host + "\" may contain only letters, digits, '.', '-' and '_' " +
           "(write an IPv6 address as [address]:port)";
    return std::nullopt;
  }
  if (port_text.size() > 5 || port_text.find_first_not_of("0123456789") != std::string::npos ||
      std::stoi(port_text) < 1 || std::stoi(port_text) > 65535) {
    *why = "port must be a number in [1, 65535], got \"" + port_text + "\"";
    return std::nullopt;
  }
  return std::make_pair(host, static_cast<uint16_t>(std::stoi(port_text)));
}

const std::vector<std::pair<std::string, PeerRole>> kRoles = {{"robot", PeerRole::kRobot},
                                                              {"helper", PeerRole::kHelper}};

void ReadPeer(Section s, DaemonConfig& c) {
  if (auto id = s.String("id", true)) {
    const Status st = net::ValidatePeerId(*id);
    if (st.ok()) {
      c.self_id = *id;
    } else {
      s.Bad(*s.Get("id", false), "id", st.message());
    }
  }
  if (auto role = s.Enum("role", kRoles)) c.role = *role;
  if (auto listen = s.String("listen")) {
    std::string why;
    if (auto hp = ParseHostPort(*listen, &why)) {
      c.listen_host = hp->first;
      c.listen_port = hp->second;
    } else {
      s.Bad(*s.Get("listen", false), "listen", why);
    }
  }
  s.Finish();
}

void ReadTls(Section s, DaemonConfig& c) {
  const std::pair<const char*, std::string*> keys[] = {
      {"ca", &c.ca_path}, {"certificate", &c.cert_path}, {"key", &c.key_path}};
  for (const auto& [key, out] : keys) {
    if (auto v = s.String(key, true)) {
      if (v->empty()) {
        s.Bad(*s.Get(key, false), key, "must not be empty");
      } else {
        *out = *v;
      }
    }
  }
  s.Finish();
}

// [[peers]]: an array of tables; ids valid, distinct and not this peer's.
void ReadPeers(const toml::node* node, DaemonConfig& c, Errors& errors) {
  if (node == nullptr) return;
  const toml::array* arr = node->as_array();
  if (arr == nullptr || !arr->is_array_of_tables()) {
    errors.Add(node->source(), "peers", "must be an array of tables ([[peers]])");
    return;
  }
  std::map<std::string, int> seen;  // id -> line
  for (size_t i = 0; i < arr->size(); ++i) {
    const toml::table* t = (*arr)[i].as_table();
    Section s(t, "peers[" + std::to_string(i) + "]", errors);
    PeerEntry p;
    bool ok = true;
    if (auto id = s.String("id", true)) {
      const toml::node& n = *s.Get("id", false);
      const Status st = net::ValidatePeerId(*id);
      if (!st.ok()) {
        s.Bad(n, "id", st.message());
        ok = false;
      } else if (*id == c.self_id) {
        s.Bad(n, "id", "\"" + *id + "\" is this peer ([peer] id); list only the other peers");
        ok = false;
      } else if (auto it = seen.find(*id); it != seen.end()) {
        s.Bad(n, "id", "duplicate peer id \"" + *id + "\" (first at line " +
                           std::to_string(it->second) + ")");
        ok = false;
      } else {
        seen[*id] = static_cast<int>(n.source().begin.line);
        p.id = *id;
      }
    } else {
      ok = false;
    }
    if (auto role = s.Enum("role", kRoles)) p.role = *role;
    if (auto address = s.String("address", true)) {
      std::string why;
      if (auto hp = ParseHostPort(*address, &why)) {
        p.host = hp->first;
        p.port = hp->second;
      } else {
        s.Bad(*s.Get("address", false), "address", why);
        ok = false;
      }
    } else {
      ok = false;
    }
    s.Finish();
    if (ok) c.peers.push_back(std::move(p));
  }
}

}  // namespace

int ApiConfig::PerUidCap() const {
  const int all = std::max(1, max_clients);
  const int cap = max_clients_per_uid > 0 ? max_clients_per_uid : all / 2;
  return std::clamp(cap, 1, all);
}

namespace {

void ReadApi(Section s, ApiConfig& a) {
  if (auto path = s.String("socket")) {
    const toml::node& n = *s.Get("socket", false);
    if (path->empty() || path->front() != '/') {
      s.Bad(n, "socket", "must be an absolute path");
    } else if (path->size() > 107) {  // sizeof(sockaddr_un::sun_path) - 1
      s.Bad(n, "socket", "a Unix socket path may have at most 107 bytes");
    } else {
      a.socket = *path;
    }
  }
  if (auto group = s.String("group")) a.group = *group;
  if (auto mode = s.String("mode")) {
    const toml::node& n = *s.Get("mode", false);
    if (mode->empty() || mode->size() > 4 || mode->find_first_not_of("01234567") != std::string::npos) {
      s.Bad(n, "mode", "must be an octal string such as \"0660\", got \"" + *mode + "\"");
    } else if (const uint32_t m = static_cast<uint32_t>(std::stoul(*mode, nullptr, 8)); m > 0777) {
      s.Bad(n, "mode", "must be at most \"0777\" (no setuid, setgid or sticky bits)");
    } else if ((m & 0007) != 0) {
      s.Bad(n, "mode", "must not grant access to others (only the daemon's group may connect)");
    } else {
      a.mode = m;
    }
  }
  if (auto v = s.Int("max_request_bytes", 1024, 16 << 20)) a.max_request_bytes = static_cast<size_t>(*v);
  if (auto v = s.Int("max_clients", 1, 4096)) a.max_clients = static_cast<int>(*v);
  if (auto v = s.Int("max_clients_per_uid", 0, 4096)) a.max_clients_per_uid = static_cast<int>(*v);
  using std::chrono::milliseconds;
  if (auto v = s.Int("line_timeout_ms", 100, 600000)) a.line_timeout = milliseconds(*v);
  if (auto v = s.Int("idle_timeout_ms", 1000, 86400000)) a.idle_timeout = milliseconds(*v);
  if (auto v = s.Int("refusal_log_interval_ms", 1000, 3600000)) {
    a.refusal_log_interval = milliseconds(*v);
  }
  s.Finish();
}

void ReadAuction(Section s, AuctionConfig& a) {
  using privauction::AuctionAlgorithm;
  using privauction::MatchTest;
  if (auto v = s.Enum<AuctionAlgorithm>(
          "algorithm", {{"bertsekas", AuctionAlgorithm::kBertsekas}, {"paper", AuctionAlgorithm::kPaper}})) {
    a.algorithm = *v;
  }
  if (auto v = s.Int("value_bits", 2, 40)) a.value_bits = static_cast<int>(*v);
  if (auto v = s.Enum<ValueRange>("value_range", {{"derived", ValueRange::kDerived},
                                                  {"ceiling", ValueRange::kCeiling}})) {
    a.value_range = *v;
  }
  if (auto v = s.Int("kappa", 40, 80)) a.kappa = static_cast<int>(*v);
  if (auto v = s.Int("epsilon", 1, int64_t{1} << 20)) a.epsilon = *v;
  if (auto v = s.Enum<MatchTest>(
          "match", {{"exact", MatchTest::kExact}, {"schwartz-zippel", MatchTest::kSchwartzZippel}})) {
    a.match = *v;
  }
  if (auto v = s.Int("sz_trials", 1, 64)) a.sz_trials = static_cast<int>(*v);
  if (auto v = s.Int("max_iterations", 1, 1000000)) a.max_iterations = static_cast<int>(*v);
  if (auto v = s.Int("fixed_iterations", 0, 1000000)) a.fixed_iterations = static_cast<int>(*v);
  if (auto v = s.Int("max_tasks", 1, 256)) a.max_tasks = static_cast<int>(*v);
  if (auto v = s.Int("quorum", 0, kMaxFleetPeers)) a.quorum = static_cast<int>(*v);
  if (auto v = s.Int("gather_ms", 0, 600000)) a.gather = std::chrono::milliseconds(*v);
  if (auto v = s.Int("committee_quorum", 0, kMaxFleetPeers)) {
    a.committee_quorum = static_cast<int>(*v);
  }
  using privauction::ArgmaxMethod;
  using privauction::Relay;
  using privauction::SquareOpening;
  using R = std::optional<Relay>;
  using A = std::optional<ArgmaxMethod>;
  using Q = std::optional<SquareOpening>;
  if (auto v = s.Enum<R>("relay", {{"auto", R()}, {"all-to-all", Relay::kAllToAll},
                                   {"king", Relay::kKing}})) {
    a.variants.relay = *v;
  }
  if (auto v = s.Enum<A>("argmax", {{"auto", A()}, {"all-pairs", ArgmaxMethod::kAllPairs},
                                    {"tournament", ArgmaxMethod::kTournament}})) {
    a.variants.argmax = *v;
  }
  if (auto v = s.Enum<Q>("squares", {{"auto", Q()}, {"reduced", SquareOpening::kReduced},
                                     {"direct", SquareOpening::kDirect}})) {
    a.variants.squares = *v;
  }
  using privauction::PrfKind;
  if (auto v = s.Enum<PrfKind>("prf", {{"aes", PrfKind::kAes128},
                                       {"chacha20", PrfKind::kChaCha20}})) {
    a.prf = *v;
  }
  using privauction::Security;
  if (auto v = s.Enum<Security>("security", {{"semi-honest", Security::kSemiHonest},
                                             {"malicious", Security::kMalicious}})) {
    a.security = *v;
  }
  if (auto v = s.Number("link_rtt_ms", 0, 10000)) a.link.rtt_ms = *v;
  if (auto v = s.Number("link_mbit", 0.001, 1e6)) a.link.mbit = *v;
  if (const toml::node* n = s.Get("committee", false)) {
    const toml::array* arr = n->as_array();
    bool ok = arr != nullptr;
    if (ok) {
      for (const toml::node& id : *arr) {
        if (!id.is_string()) {
          ok = false;
          break;
        }
        a.committee.emplace_back(id.as_string()->get());
      }
    }
    if (!ok) {
      a.committee.clear();
      s.Bad(*n, "committee", "must be an array of peer ids, e.g. [\"helper-01\", \"helper-02\", "
                             "\"robot-03\"]");
    }
  }
  s.Finish();
}

// The committee names at least 3 distinct peers of this fleet.
void CheckCommittee(const toml::table& root, const DaemonConfig& c, Errors& errors) {
  const auto& ids = c.auction.committee;
  if (ids.empty()) return;
  const toml::node* auction = root.get("auction");
  const toml::node* node = auction && auction->as_table() ? auction->as_table()->get("committee")
                                                          : nullptr;
  const toml::source_region where = node ? node->source() : toml::source_region{};
  std::set<std::string> seen;
  for (const std::string& id : ids) {
    const bool known = id == c.self_id || std::any_of(c.peers.begin(), c.peers.end(),
                                                      [&](const PeerEntry& p) { return p.id == id; });
    if (!known) {
      errors.Add(where, "auction.committee",
                 "\"" + id + "\" is neither this peer nor one of [[peers]]");
    }
    if (!seen.insert(id).second) {
      errors.Add(where, "auction.committee", "\"" + id + "\" is named twice");
    }
  }
  if (seen.size() < 3) {
    errors.Add(where, "auction.committee",
               "a committee needs at least 3 members (t = floor((C - 1) / 2) >= 1), got " +
                   std::to_string(seen.size()));
  }
  const int members = static_cast<int>(seen.size());
  const int q = c.auction.committee_quorum, least = std::max(3, members / 2 + 1);
  if (q != 0 && (q < least || q > members)) {
    errors.Add(where, "auction.committee_quorum",
               "is " + std::to_string(q) + "; with " + std::to_string(members) +
                   " members it must be 0 (every member) or " + std::to_string(least) + ".." +
                   std::to_string(members) +
                   " (a strict majority of the members and at least 3)");
  }
}

void ReadTimeouts(Section s, TimeoutConfig& t) {
  using std::chrono::milliseconds;
  if (auto v = s.Int("submit_s", 1, 7 * 86400)) t.submit = std::chrono::seconds(*v);
  if (auto v = s.Int("receive_ms", 100, 86400000)) t.receive = milliseconds(*v);
  if (auto v = s.Int("progress_ms", 1000, 86400000)) t.progress = milliseconds(*v);
  if (auto v = s.Int("dead_after_ms", 100, 600000)) t.dead_after = milliseconds(*v);
  if (auto v = s.Int("heartbeat_ms", 10, 60000)) t.heartbeat = milliseconds(*v);
  if (auto v = s.Int("handshake_ms", 100, 600000)) t.handshake = milliseconds(*v);
  if (auto v = s.Int("setup_ms", 100, 600000)) t.setup = milliseconds(*v);
  if (t.heartbeat >= t.dead_after) {  // both defaults are fine, so one of them is set
    const char* key = s.Get("heartbeat_ms", false) != nullptr ? "heartbeat_ms" : "dead_after_ms";
    if (const toml::node* n = s.Get(key, false)) {
      s.Bad(*n, key, "heartbeat_ms (" + std::to_string(t.heartbeat.count()) +
                         ") must be less than dead_after_ms (" +
                         std::to_string(t.dead_after.count()) + ")");
    }
  }
  s.Finish();
}

void ReadResults(Section s, ResultsConfig& r) {
  if (auto v = s.Int("keep_s", 1, 30 * 86400)) r.keep = std::chrono::seconds(*v);
  if (auto v = s.Int("keep_count", 1, 100000)) r.keep_count = static_cast<int>(*v);
  s.Finish();
}

void ReadLog(Section s, std::string& level) {
  if (auto v = s.Enum<std::string>("level", {{"trace", "trace"},
                                            {"debug", "debug"},
                                            {"info", "info"},
                                            {"warn", "warn"},
                                            {"error", "error"}})) {
    level = *v;
  }
  s.Finish();
}

// t = floor((N - 1) / 2) >= 1 needs N >= 3; an auction needs a robot.
void CheckFleet(const toml::table& root, const DaemonConfig& c, Errors& errors) {
  const toml::node* peers = root.get("peers");
  const toml::node* peer = root.get("peer");
  const toml::source_region where =
      peers ? peers->source() : (peer ? peer->source() : toml::source_region{});
  // A [[peers]] entry with an error of its own is reported already and missing from c.peers:
  // the fleet's size and roles are not known, and a hint from the rest would be wrong.
  const toml::array* entries = peers ? peers->as_array() : nullptr;
  if (peers != nullptr && (entries == nullptr || entries->size() != c.peers.size())) return;
  const size_t n = 1 + c.peers.size();
  if (n < 3) {
    errors.Add(where, "peers",
               "the fleet has " + std::to_string(n) + " peer" + (n == 1 ? "" : "s") +
                   " in total; with fewer than 3 the collusion threshold t is 0 and every daemon "
                   "would see every valuation: add a helper peer ([[peers]] with role = "
                   "\"helper\") so that N >= 3");
  }
  const bool any_robot = c.role == PeerRole::kRobot ||
                         std::any_of(c.peers.begin(), c.peers.end(),
                                     [](const PeerEntry& p) { return p.role == PeerRole::kRobot; });
  if (!any_robot) errors.Add(where, "peers", "the fleet has no robot; an auction needs one");
  if (n > static_cast<size_t>(kMaxFleetPeers)) {
    errors.Add(where, "peers", "the fleet has " + std::to_string(n) + " peers; at most " +
                                   std::to_string(kMaxFleetPeers) + " are supported");
  }
  const int robots = static_cast<int>(
      (c.role == PeerRole::kRobot ? 1 : 0) +
      std::count_if(c.peers.begin(), c.peers.end(),
                    [](const PeerEntry& p) { return p.role == PeerRole::kRobot; }));
  const int majority = robots / 2 + 1;
  if (c.auction.quorum != 0 && (c.auction.quorum < majority || c.auction.quorum > robots)) {
    const toml::node* auction = root.get("auction");
    errors.Add(auction ? auction->source() : where, "auction.quorum",
               "is " + std::to_string(c.auction.quorum) + "; with " + std::to_string(robots) +
                   " registered robots it must be 0 (a strict majority, " +
                   std::to_string(majority) + ") or " + std::to_string(majority) + ".." +
                   std::to_string(robots) +
                   " (less than a majority would let two halves of a split fleet both run "
                   "one auction)");
  }
}

}  // namespace

int QuorumOf(const AuctionConfig& a, int registered_robots) {
  return a.quorum > 0 ? a.quorum : registered_robots / 2 + 1;
}

int CommitteeQuorumOf(const AuctionConfig& a) {
  return a.committee_quorum > 0 ? a.committee_quorum : static_cast<int>(a.committee.size());
}

std::vector<std::string> UnlinkedPeers(const DaemonConfig& c) {
  const auto& committee = c.auction.committee;
  auto member = [&](const std::string& id) {
    return std::find(committee.begin(), committee.end(), id) != committee.end();
  };
  std::vector<std::string> out;
  if (committee.empty() || member(c.self_id)) return out;
  for (const PeerEntry& p : c.peers) {
    if (!member(p.id)) out.push_back(p.id);
  }
  return out;
}

Result<DaemonConfig> ParseConfig(std::string_view text, const std::string& path) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    return Status::InvalidArgument(path + ":" + std::to_string(e.source().begin.line) +
                                   ": syntax error: " + std::string(e.description()) +
                                   " (column " + std::to_string(e.source().begin.column) + ")");
  }
  DaemonConfig c;
  c.path = path;
  Errors errors(path);
  const auto table = [&](const char* name) -> const toml::table* {
    const toml::node* n = root.get(name);
    if (n == nullptr) return nullptr;
    if (!n->is_table()) {
      errors.Add(n->source(), name, std::string("must be a table ([") + name + "])");
      return nullptr;
    }
    return n->as_table();
  };
  for (const auto& [key, node] : root) {
    static const std::set<std::string> kSections = {"peer",   "tls",      "peers",   "api",
                                                    "auction", "timeouts", "results", "log"};
    if (kSections.count(std::string(key.str())) == 0) {
      errors.Add(key.source(), std::string(key.str()), "unknown section or key");
    }
  }
  ReadPeer(Section(table("peer"), "peer", errors), c);
  ReadTls(Section(table("tls"), "tls", errors), c);
  ReadPeers(root.get("peers"), c, errors);
  ReadApi(Section(table("api"), "api", errors), c.api);
  ReadAuction(Section(table("auction"), "auction", errors), c.auction);
  ReadTimeouts(Section(table("timeouts"), "timeouts", errors), c.timeouts);
  ReadResults(Section(table("results"), "results", errors), c.results);
  ReadLog(Section(table("log"), "log", errors), c.log_level);
  CheckCommittee(root, c, errors);
  CheckFleet(root, c, errors);
  if (!errors.empty()) return errors.ToStatus();
  return c;
}

Result<DaemonConfig> LoadConfig(const std::string& path) {
  PA_ASSIGN_OR_RETURN(std::string text, net::ReadTextFile(path));
  return ParseConfig(text, path);
}

privauction::AuctionParams AuctionParamsFor(const AuctionConfig& c) {
  privauction::AuctionParams p;
  p.algorithm = c.algorithm;
  p.ell = c.value_bits;
  p.kappa = c.kappa;
  p.epsilon = c.epsilon;
  p.match = c.match;
  p.sz_trials = c.sz_trials;
  p.max_iterations = c.max_iterations;
  p.fixed_iterations = c.fixed_iterations;
  return p;
}

}  // namespace privauctiond
