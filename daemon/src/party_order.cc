#include "privauctiond/party_order.h"

#include <algorithm>
#include <chrono>

#include "privauctiond/net/frame_codec.h"
#include "privauctiond/net/session_setup.h"

namespace privauctiond {

using privauction::Bytes;
using privauction::Clock;
using privauction::Result;
using privauction::Status;

namespace {
constexpr auto kSlice = std::chrono::milliseconds(50);
}  // namespace

PartyOrder PartyOrder::Make(const std::vector<std::string>& mesh_ids,
                            const std::vector<PeerRole>& mesh_roles,
                            const std::vector<std::string>& committee) {
  return Among(mesh_ids, mesh_roles, committee, std::vector<bool>(mesh_ids.size(), true));
}

PartyOrder PartyOrder::Among(const std::vector<std::string>& mesh_ids,
                             const std::vector<PeerRole>& mesh_roles,
                             const std::vector<std::string>& committee,
                             const std::vector<bool>& participant) {
  PartyOrder o;
  const int n = static_cast<int>(mesh_ids.size());
  std::vector<int> robots, helpers;
  for (int i = 0; i < n; ++i) {
    if (i < static_cast<int>(participant.size()) && participant[i]) {
      (mesh_roles[i] == PeerRole::kRobot ? robots : helpers).push_back(i);
    }
  }
  auto by_id = [&](int a, int b) { return mesh_ids[a] < mesh_ids[b]; };
  std::sort(robots.begin(), robots.end(), by_id);
  std::sort(helpers.begin(), helpers.end(), by_id);
  o.robots = static_cast<int>(robots.size());
  o.helpers = static_cast<int>(helpers.size());
  o.to_mesh = robots;
  o.to_mesh.insert(o.to_mesh.end(), helpers.begin(), helpers.end());
  o.to_core.assign(n, -1);
  for (int c = 0; c < static_cast<int>(o.to_mesh.size()); ++c) {
    o.to_core[o.to_mesh[c]] = c;
    o.ids.push_back(mesh_ids[o.to_mesh[c]]);
    o.roles.push_back(mesh_roles[o.to_mesh[c]]);
    if (std::find(committee.begin(), committee.end(), o.ids.back()) != committee.end()) {
      o.committee.push_back(c);
    }
  }
  return o;
}

void ProposalStash::Put(int peer, uint64_t session, Bytes proposal) {
  std::lock_guard<std::mutex> lock(mu_);
  auto& q = stash_[peer];
  q.emplace_back(session, std::move(proposal));
  while (q.size() > kPerPeer) q.pop_front();
}

std::optional<Bytes> ProposalStash::Take(int peer, uint64_t session) {
  std::lock_guard<std::mutex> lock(mu_);
  auto& q = stash_[peer];
  for (auto it = q.begin(); it != q.end(); ++it) {
    if (it->first == session) {
      Bytes b = std::move(it->second);
      q.erase(it);
      return b;
    }
  }
  return std::nullopt;
}

OrderedTransport::OrderedTransport(privauction::Transport& base, const PartyOrder& order,
                                   uint64_t session, ProposalStash& stash)
    : base_(base), order_(order), session_(session), stash_(stash) {}

Status OrderedTransport::Send(int to, uint64_t session, uint64_t step, Bytes payload) {
  if (to < 0 || to >= parties()) return Status::InvalidArgument("no such party " + std::to_string(to));
  if (step != net::kSetupStep) {
    last_step_.store(step, std::memory_order_relaxed);
    bytes_sent_.fetch_add(payload.size(), std::memory_order_relaxed);
  }
  return base_.Send(order_.to_mesh[to], session, step, std::move(payload));
}

Result<Bytes> OrderedTransport::Receive(int from, uint64_t session, uint64_t step,
                                        Clock::time_point deadline) {
  if (from < 0 || from >= parties()) {
    return Status::InvalidArgument("no such party " + std::to_string(from));
  }
  const int mesh_from = order_.to_mesh[from];
  if (step == net::kSetupStep) {
    if (std::optional<Bytes> early = stash_.Take(mesh_from, session_)) return std::move(*early);
  }
  while (true) {
    if (cancelled_) {
      return Status::Aborted(privauction::AbortInfo{session_, step, self(),
                                                    privauction::StatusCode::kUnavailable,
                                                    self()});
    }
    const auto slice_end = std::min(deadline, Clock::now() + kSlice);
    Result<Bytes> r = base_.Receive(mesh_from, session, step, slice_end);
    if (!r.ok()) {
      // The slice ran out (not the base's own bound, such as the TLS transport's progress
      // bound, which ends a wait before its deadline): wait on.
      const auto now = Clock::now();
      if (r.status().code() == privauction::StatusCode::kDeadlineExceeded && now >= slice_end &&
          now < deadline) {
        continue;
      }
      return r;
    }
    if (step == net::kSetupStep) {
      Result<net::SessionProposal> p = net::DecodeProposal(*r);
      if (p.ok() && p->session_id != session_) {
        stash_.Put(mesh_from, p->session_id, std::move(r).value());
        continue;
      }
    }
    return r;
  }
}

void OrderedTransport::SendAbort(uint64_t session, const Bytes& encoded_abort) {
  base_.SendAbort(session, encoded_abort);
}

std::vector<std::pair<int, Bytes>> OrderedTransport::CollectAborts(uint64_t session,
                                                                   Clock::time_point until) {
  auto aborts = base_.CollectAborts(session, until);
  std::vector<std::pair<int, Bytes>> out;
  for (auto& [sender, payload] : aborts) {  // a peer outside the participants is not heard
    if (sender >= 0 && sender < static_cast<int>(order_.to_core.size()) &&
        order_.to_core[sender] >= 0) {
      out.emplace_back(order_.to_core[sender], std::move(payload));
    }
  }
  return out;
}

void OrderedTransport::EndSession(uint64_t session) { base_.EndSession(session); }

}  // namespace privauctiond
