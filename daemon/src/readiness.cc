#include "privauctiond/readiness.h"

namespace privauctiond {

namespace {
bool Same(const ReadyEntry& e, const ReadyEntry& want) { return SameList(e, want); }
}  // namespace

ReadinessTable::ReadinessTable(std::vector<std::string> ids, std::vector<PeerRole> roles,
                               int self)
    : ids_(std::move(ids)), roles_(std::move(roles)), self_(self), peers_(ids_.size()) {}

void ReadinessTable::SetPeer(int peer, const ReadyMessage& m) {
  ReadySet set;
  for (const auto& e : m.entries) set[e.auction] = e;
  peers_[peer] = std::move(set);
}

void ReadinessTable::ClearPeer(int peer) { peers_[peer].clear(); }

std::vector<std::string> ReadinessTable::NotReady(const ReadyEntry& want,
                                                  const ReadySet& own) const {
  std::vector<std::string> out;
  for (size_t p = 0; p < ids_.size(); ++p) {
    if (roles_[p] != PeerRole::kRobot || (!unseen_.empty() && unseen_[p])) continue;
    const ReadySet& set = static_cast<int>(p) == self_ ? own : peers_[p];
    auto it = set.find(want.auction);
    if (it == set.end() || !Same(it->second, want)) out.push_back(ids_[p]);
  }
  return out;
}

std::optional<ReadyEntry> ReadinessTable::Reference(const std::string& auction,
                                                    const ReadySet& own) const {
  if (auto it = own.find(auction); it != own.end()) return it->second;
  for (size_t p = 0; p < ids_.size(); ++p) {
    if (roles_[p] != PeerRole::kRobot || static_cast<int>(p) == self_) continue;
    if (auto it = peers_[p].find(auction); it != peers_[p].end()) return it->second;
  }
  return std::nullopt;
}

const ReadyEntry* ReadinessTable::Of(int peer, const std::string& auction) const {
  if (peer < 0 || peer >= static_cast<int>(peers_.size()) || peer == self_) return nullptr;
  auto it = peers_[peer].find(auction);
  return it == peers_[peer].end() ? nullptr : &it->second;
}

std::set<std::string> ReadinessTable::AnnouncedIds() const {
  std::set<std::string> ids;
  for (size_t p = 0; p < ids_.size(); ++p) {
    if (roles_[p] != PeerRole::kRobot || static_cast<int>(p) == self_) continue;
    for (const auto& [id, e] : peers_[p]) ids.insert(id);
  }
  return ids;
}

std::optional<ReadyEntry> ReadinessTable::Clash(const ReadyEntry& want,
                                                std::string* robot) const {
  for (size_t p = 0; p < ids_.size(); ++p) {
    if (roles_[p] != PeerRole::kRobot || static_cast<int>(p) == self_) continue;
    auto it = peers_[p].find(want.auction);
    if (it != peers_[p].end() && !Same(it->second, want)) {
      if (robot != nullptr) *robot = ids_[p];
      return it->second;
    }
  }
  return std::nullopt;
}

}  // namespace privauctiond
