// Readiness of a fleet's robots (doc/daemon.md "Readiness"): the ready set each peer last
// announced, and the rules built on it: which robots are not ready for an auction, which task
// list and value range an auction waits with, whether they clash with another robot's. Public
// metadata only. This robot's own ready set is passed in by the caller (it lives with its
// submissions).
//
// Thread-compatible: the service calls it under its own lock.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "privauctiond/config.h"
#include "privauctiond/control_message.h"

namespace privauctiond {

using ReadySet = std::map<std::string, ReadyEntry>;  // by auction id

// The same task list and value range (the attempt aside).
inline bool SameList(const ReadyEntry& a, const ReadyEntry& b) {
  return a.tasks == b.tasks && a.task_hash == b.task_hash && a.value_bits == b.value_bits;
}

class ReadinessTable {
 public:
  // `ids` is the mesh's sorted fleet, `roles` one per id, `self` this daemon's mesh index.
  ReadinessTable(std::vector<std::string> ids, std::vector<PeerRole> roles, int self);
  // Committee mode, a client: robots it keeps no link with are not judged (it cannot hear
  // them; the coordinator, a member, does).
  void SetUnseen(std::vector<bool> unseen) { unseen_ = std::move(unseen); }

  void SetPeer(int peer, const ReadyMessage& m);  // replaces what `peer` announced
  void ClearPeer(int peer);                       // its link went down

  // Robots (ids, in mesh order; this one too, judged by `own`) not ready for `want.auction`
  // with want's task list and value range: never announced it, or announced another task list
  // or another value_bits.
  std::vector<std::string> NotReady(const ReadyEntry& want, const ReadySet& own) const;
  // The task list and value range `auction` waits with: this robot's own, else the first
  // robot's (mesh order) that announced it; nullopt if nobody did.
  std::optional<ReadyEntry> Reference(const std::string& auction, const ReadySet& own) const;
  // What robot peer `peer` announced for `auction`, if anything (not this daemon).
  const ReadyEntry* Of(int peer, const std::string& auction) const;
  // Every id some robot peer announced.
  std::set<std::string> AnnouncedIds() const;
  // The first robot peer that announced `want.auction` with another task list or value_bits,
  // if any (and its id in `robot`).
  std::optional<ReadyEntry> Clash(const ReadyEntry& want, std::string* robot) const;

 private:
  std::vector<std::string> ids_;
  std::vector<PeerRole> roles_;
  int self_;
  std::vector<ReadySet> peers_;  // by mesh index
  std::vector<bool> unseen_;     // by mesh index; empty: every peer is seen
};

}  // namespace privauctiond
