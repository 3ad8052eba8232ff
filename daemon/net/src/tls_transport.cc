#include "privauctiond/net/tls_transport.h"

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
      mailbox_(mesh.parties(), max_parked_bytes_per_peer),
      max_parked_(max_parked_bytes_per_peer),
      attached_(attach) {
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
  if (!mesh_.Send(to, std::move(frame))) {
    return Status::Unavailable("link to party " + std::to_string(to) + " (" +
                               mesh_.fleet()[to] + ") is down or its send queue is full");
  }
  return Status::Ok();
}

Result<Bytes> TlsTransport::Receive(int from, uint64_t session, uint64_t step,
                                    Clock::time_point deadline) {
  return mailbox_.Take(from, session, step, deadline);
}

void TlsTransport::SendAbort(uint64_t session, const Bytes& encoded) {
  for (int p = 0; p < parties(); ++p) {
    if (p == self()) continue;
    mesh_.Send(p, std::make_shared<const Bytes>(EncodeLinkFrame(
                      LinkFrameType::kAbort, session, 0, static_cast<uint32_t>(self()),
                      encoded.data(), encoded.size())));
  }
}

std::vector<std::pair<int, Bytes>> TlsTransport::CollectAborts(uint64_t session,
                                                              Clock::time_point until) {
  return mailbox_.CollectAborts(session, self(), until);
}

void TlsTransport::EndSession(uint64_t session) { mailbox_.EndSession(session); }

void TlsTransport::OnMeshFrame(int peer, LinkFrame frame) {
  FrameType type = FrameType::kData;
  switch (frame.type) {
    case LinkFrameType::kData:
      if (frame.step == kSetupStep) return;  // only kSetup frames may use the set-up step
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
      return;  // hello and heartbeat never reach here (the link handles them)
  }
  if (!mailbox_.Deliver(Frame{type, frame.session, frame.step, peer, std::move(frame.payload)})) {
    mailbox_.DropSender(peer);
    mesh_.Disconnect(peer, "out of protocol: more than " + std::to_string(max_parked_ >> 20) +
                               " MiB of frames parked from this peer");
  }
}

void TlsTransport::OnLinkState(int peer, bool up) { mailbox_.SetLinkLost(peer, !up); }

}  // namespace privauctiond::net
