#include "privauction/testkit/loopback_fleet.h"

#include <algorithm>
#include <cstdio>

#include <spdlog/sinks/stdout_sinks.h>

namespace privauction::testkit {

using privauction::Result;
using privauction::Status;

Result<std::unique_ptr<LoopbackFleet>> LoopbackFleet::Start(const LoopbackFleetOptions& o) {
  if (o.parties < 2 || o.parties > 64) {
    return Status::InvalidArgument("a loopback fleet needs 2 to 64 parties");
  }
  PA_ASSIGN_OR_RETURN(TestPki pki, TestPki::Create("privauction loopback fleet CA"));
  std::unique_ptr<LoopbackFleet> fleet(new LoopbackFleet(std::move(pki)));
  std::shared_ptr<spdlog::logger> base = o.log;
  if (base == nullptr) {
    base = std::make_shared<spdlog::logger>("fleet",
                                            std::make_shared<spdlog::sinks::stderr_sink_mt>());
    base->set_level(spdlog::level::warn);
  }
  for (int i = 0; i < o.parties; ++i) {
    char id[32];
    std::snprintf(id, sizeof(id), "%s%02d", o.id_prefix.c_str(), i);
    fleet->ids_.push_back(id);
  }
  const auto client = [&](int i) {
    return !o.committee.empty() &&
           std::find(o.committee.begin(), o.committee.end(), i) == o.committee.end();
  };
  const auto linked = [&](int i, int j) { return !client(i) || !client(j); };
  for (int i = 0; i < o.parties; ++i) {
    auto party = std::make_unique<Party>();
    PA_ASSIGN_OR_RETURN(PemCredential cred, fleet->pki_.Issue(fleet->ids_[i]));
    party->credentials = privauctiond::net::TlsCredentials{fleet->pki_.ca_cert_pem(), cred.cert_pem, cred.key_pem};
    PA_ASSIGN_OR_RETURN(auto tls, privauctiond::net::MakeMeshTlsContext(party->credentials));
    privauctiond::net::MeshOptions mo;
    mo.self_id = fleet->ids_[i];
    mo.timing = o.timing;
    mo.backoff_initial = std::chrono::milliseconds(20);
    mo.backoff_max = std::chrono::milliseconds(500);
    mo.max_pending_per_address = o.max_pending_per_address;
    for (int j = 0; j < o.parties; ++j) {
      if (j == i) continue;
      mo.peers.push_back(privauctiond::net::PeerAddress{fleet->ids_[j], "127.0.0.1", 0});
      if (!linked(i, j)) mo.unlinked.push_back(fleet->ids_[j]);
    }
    auto log = std::make_shared<spdlog::logger>(fleet->ids_[i], base->sinks().begin(),
                                                base->sinks().end());
    log->set_level(base->level());
    party->io = std::make_unique<privauctiond::net::IoThread>();
    PA_ASSIGN_OR_RETURN(party->mesh, privauctiond::net::PeerMesh::Create(party->io->io(), mo, tls, log));
    party->transport = std::make_unique<privauctiond::net::TlsTransport>(*party->mesh);
    PA_RETURN_IF_ERROR(party->mesh->Listen());
    fleet->parties_.push_back(std::move(party));
  }
  fleet->relays_.resize(o.parties);
  for (int i = 0; i < o.parties; ++i) {
    fleet->relays_[i].resize(o.parties);
    for (int j = i + 1; j < o.parties; ++j) {  // i dials j (ids sort in index order)
      if (!linked(i, j)) continue;
      uint16_t port = fleet->mesh(j).listen_port();
      if (o.relay) {
        const boost::asio::ip::tcp::endpoint target(boost::asio::ip::address_v4::loopback(), port);
        RelayOptions ro = *o.relay;
        ro.seed = o.relay->seed * 1000003 + static_cast<uint64_t>(i * 64 + j);
        PA_ASSIGN_OR_RETURN(fleet->relays_[i][j], DelayRelay::Start(target, ro));
        port = fleet->relays_[i][j]->port();
      }
      fleet->mesh(i).SetPeerAddress(fleet->ids_[j], "127.0.0.1", port);
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < o.parties; ++i) fleet->mesh(i).StartDialing();
  const auto deadline = t0 + o.connect_timeout;
  for (int i = 0; i < o.parties; ++i) {
    if (!fleet->mesh(i).WaitAllUp(deadline)) {
      std::string missing;
      const auto links = fleet->mesh(i).Links();
      for (int j = 0; j < o.parties; ++j) {
        if (j != i && links[j].linked && !links[j].up) {
          missing = fleet->ids_[j] + (links[j].last_error.empty() ? "" : ": " + links[j].last_error);
          break;
        }
      }
      return Status::DeadlineExceeded("loopback fleet: " + fleet->ids_[i] + " has no link to " +
                                      missing);
    }
  }
  fleet->connect_ms_ =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return fleet;
}

LoopbackFleet::~LoopbackFleet() {
  for (auto& p : parties_) p->mesh->Stop();
  for (auto& p : parties_) p->io->Stop();
  relays_.clear();
}

std::vector<privauction::Transport*> LoopbackFleet::transports() {
  std::vector<privauction::Transport*> out;
  for (auto& p : parties_) out.push_back(p->transport.get());
  return out;
}

std::vector<double> LoopbackFleet::handshake_ms() const {
  std::vector<double> out;
  for (int i = 0; i < parties(); ++i) {
    const auto links = parties_[i]->mesh->Links();
    for (int j = i + 1; j < parties(); ++j) {
      if (links[j].linked) out.push_back(links[j].handshake_ms);
    }
  }
  return out;
}

DelayRelay* LoopbackFleet::relay(int from, int to) {
  if (from > to) std::swap(from, to);
  return relays_[from][to].get();
}

void LoopbackFleet::Kill(int i) {
  parties_[i]->mesh->Stop();
  parties_[i]->io->Stop();
}

}  // namespace privauction::testkit
