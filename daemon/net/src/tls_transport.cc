#include "privauctiond/net/tls_transport.h"

#include "privauction/committee.h"

#include <algorithm>
#include <string>

#include "privauction/random.h"

namespace privauctiond::net {

using privauction::Clock;
using privauction::Frame;
using privauction::FrameType;
using privauction::Result;
using privauction::Status;

TlsTransport::TlsTransport(PeerMesh& mesh, uint64_t max_parked_bytes_per_peer, bool attach)
    : mesh_(mesh),
      mailbox_(mesh.parties(), privauction::MailboxLimits::ForPeers(max_parked_bytes_per_peer)),
      attached_(attach),
      progress_(mesh.parties()) {
  for (int p = 0; p < mesh.parties(); ++p) {
    if (p != mesh.self_index()) mailbox_.SetLinkLost(p, !mesh.IsUp(p));
  }
  if (attached_) mesh_.SetListener(this);
}

TlsTransport::~TlsTransport() {
  if (attached_) mesh_.SetListener(nullptr);
}

Status TlsTransport::Send(int to, uint64_t session, uint64_t step, Bytes payload) {
  if (to < 0 || to >= parties() || to == self()) {
    return Status::InvalidArgument("no such peer " + std::to_string(to));
  }
  const LinkFrameType type = step == kSetupStep ? LinkFrameType::kSetup : LinkFrameType::kData;
  // Payloads may carry keys (the PRSS set-up) or shares: the encoded frame is wiped when the
  // link has written it and let go of it, and the payload as soon as it is encoded.
  std::shared_ptr<const Bytes> frame(
      new Bytes(EncodeLinkFrame(type, session, step, static_cast<uint32_t>(self()),
                                payload.data(), payload.size())),
      [](const Bytes* b) {
        Bytes* owned = const_cast<Bytes*>(b);  // created non-const just above
        privauction::SecureWipe(owned->data(), owned->size());
        delete owned;
      });
  privauction::SecureWipe(payload.data(), payload.size());
  if (step != kSetupStep) NoteLocalProgress(session, step);
  if (!mesh_.Send(to, std::move(frame))) {
    return Status::Unavailable("link to party " + std::to_string(to) + " (" +
                               mesh_.fleet()[to] + ") is down or its send queue is full");
  }
  return Status::Ok();
}

Result<Bytes> TlsTransport::Receive(int from, uint64_t session, uint64_t step,
                                    Clock::time_point deadline) {
  if (step == kSetupStep || from < 0 || from >= parties() || from == self()) {
    return mailbox_.Take(from, session, step, deadline);  // set-up has its own deadline
  }
  NoteLocalProgress(session, step);
  Clock::time_point start = Clock::now();
  {
    std::lock_guard<std::mutex> lock(mu_);
    // A caller that waits in slices (the daemon's OrderedTransport, to stay cancellable) calls
    // again for the same frame after each slice: that continues the same wait.
    const bool resumed = wait_resumable_ && wait_.session == session && wait_.step == step &&
                         wait_.peer == from;
    if (resumed) start = wait_.since;
    wait_ = WaitState{true, session, step, from, mesh_.fleet()[from], start};
    wait_resumable_ = false;
  }
  struct EndWait {
    TlsTransport* t;
    bool at_callers_deadline = false;
    ~EndWait() {
      std::lock_guard<std::mutex> lock(t->mu_);
      t->wait_.waiting = false;
      t->wait_resumable_ = at_callers_deadline;
    }
  } end_wait{this};
  // Wait in slices, checking the peer's progress before each (so also on entry: a resumed
  // wait that has passed the bound ends at once, before the caller's next deadline).
  constexpr auto kSlice = std::chrono::milliseconds(250);
  for (;;) {
    if (Status stuck = CheckProgress(from, session, step, start); !stuck.ok()) return stuck;
    Result<Bytes> r = mailbox_.Take(from, session, step, std::min(deadline, Clock::now() + kSlice));
    if (r.ok() || r.status().code() != privauction::StatusCode::kDeadlineExceeded) return r;
    if (Clock::now() >= deadline) {
      end_wait.at_callers_deadline = true;
      return Status::DeadlineExceeded("peer " + mesh_.fleet()[from] + " sent nothing for step " +
                                      std::to_string(step) + " by the receive deadline");
    }
  }
}

Status TlsTransport::CheckProgress(int from, uint64_t session, uint64_t step,
                                   Clock::time_point wait_start) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (progress_bound_.count() == 0) return Status::Ok();
  const PeerProgress& p = progress_[from];
  const Clock::time_point since = p.session == session ? std::max(wait_start, p.moved) : wait_start;
  const Clock::time_point now = Clock::now();
  if (now - since < progress_bound_) return Status::Ok();
  const auto secs = std::chrono::duration_cast<std::chrono::seconds>(now - since).count();
  const std::string at = p.session == session ? "at step " + std::to_string(p.step)
                                              : std::string("not in this session");
  return Status::DeadlineExceeded("peer " + mesh_.fleet()[from] + " made no progress for " +
                                  std::to_string(secs) + " s (alive, " + at +
                                  "; waiting for its step " + std::to_string(step) + ")");
}

void TlsTransport::SetProgressBound(std::chrono::milliseconds bound) {
  std::lock_guard<std::mutex> lock(mu_);
  progress_bound_ = bound;
}

TlsTransport::WaitState TlsTransport::Waiting() const {
  WaitState w;
  {
    std::lock_guard<std::mutex> lock(mu_);
    w = wait_;
    if (!w.waiting) return WaitState{};
    const PeerProgress& p = progress_[w.peer];
    w.peer_progress_known = p.session == w.session && p.session != 0;
    w.peer_step = p.step;
    w.peer_moved = p.moved;
  }
  w.peer_up = mesh_.IsUp(w.peer);
  return w;
}

// Committee clients' frames use reserved steps above every engine step (committee.h); they say
// nothing about how far the committee's computation is, and would hide its later progress.
void TlsTransport::NotePeerProgress(int peer, uint64_t session, uint64_t step) {
  if (peer < 0 || peer >= parties() || step == kSetupStep) return;
  if (step >= privauction::kClientStepBase) return;
  std::lock_guard<std::mutex> lock(mu_);
  PeerProgress& p = progress_[peer];
  if (p.session != session || step > p.step) p = PeerProgress{session, step, Clock::now()};
}

void TlsTransport::NoteLocalProgress(uint64_t session, uint64_t step) {
  if (step >= privauction::kClientStepBase) return;
  mesh_.SetLocalProgress(session, step);
}

void TlsTransport::SendAbort(uint64_t session, const Bytes& encoded) {
  auto frame = std::make_shared<const Bytes>(EncodeLinkFrame(
      LinkFrameType::kAbort, session, 0, static_cast<uint32_t>(self()), encoded.data(),
      encoded.size()));
  {
    std::lock_guard<std::mutex> lock(mu_);
    // A later announcement for the same session (a least abort learned) replaces the earlier.
    std::erase_if(recent_aborts_, [&](const auto& entry) { return entry.first == session; });
    recent_aborts_.emplace_back(session, frame);
    if (recent_aborts_.size() > kRecentAborts) recent_aborts_.pop_front();
  }
  for (int p = 0; p < parties(); ++p) {
    if (p != self()) mesh_.Send(p, frame);
  }
}

std::vector<std::pair<int, Bytes>> TlsTransport::CollectAborts(uint64_t session,
                                                              Clock::time_point until) {
  return mailbox_.CollectAborts(session, self(), until);
}

void TlsTransport::EndSession(uint64_t session) {
  mailbox_.EndSession(session);
  mesh_.SetLocalProgress(0, 0);
}

void TlsTransport::OnMeshFrame(int peer, LinkFrame frame) {
  FrameType type = FrameType::kData;
  switch (frame.type) {
    case LinkFrameType::kHeartbeat:
      NotePeerProgress(peer, frame.session, frame.step);
      return;
    case LinkFrameType::kData:
      if (frame.step == kSetupStep) return;  // only kSetup frames may use the set-up step
      NotePeerProgress(peer, frame.session, frame.step);
      break;
    case LinkFrameType::kSetup:
      // Proposals live at (0, kSetupStep); a newer one from the same peer replaces a stale one
      // left by a set-up that failed elsewhere.
      frame.session = 0;
      frame.step = kSetupStep;
      (void)mailbox_.Take(peer, 0, kSetupStep, Clock::now());
      break;
    case LinkFrameType::kAbort:
      type = FrameType::kAbort;
      break;
    default:
      return;  // hellos never reach here (the link handles them)
  }
  Status parked =
      mailbox_.Deliver(Frame{type, frame.session, frame.step, peer, std::move(frame.payload)});
  if (!parked.ok()) {
    // Out of protocol (a bound passed, an abort out of range): this link only, and what the
    // peer parked goes with it. The auction it was in, if any, ends with the agreed abort
    // blamed on it (its link is lost).
    mailbox_.DropSender(peer);
    mesh_.Disconnect(peer, "out of protocol: " + parked.message());
  }
}

void TlsTransport::OnLinkState(int peer, bool up) {
  mailbox_.SetLinkLost(peer, !up);
  if (!up) {
    // Frames a lost link left parked for sessions this party is not running are dropped; those
    // of its running session stay (a peer that finished first and went away sent its last
    // frames just before), and so do its aborts (bounded): the agreement needs them.
    mailbox_.DropSenderData(peer);
    return;
  }
  std::vector<std::shared_ptr<const Bytes>> again;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& entry : recent_aborts_) again.push_back(entry.second);
  }
  for (const auto& frame : again) mesh_.Send(peer, frame);
}

}  // namespace privauctiond::net
