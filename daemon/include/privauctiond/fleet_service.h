// The AuctionService of a daemon in a fleet: readiness over the peer mesh, the auction queue,
// the worker thread that runs the MPC core, the results store (doc/daemon.md).
#pragma once

#include <memory>

#include <boost/asio/io_context.hpp>
#include <spdlog/logger.h>

#include "privauction/engine.h"
#include "privauctiond/auction_service.h"
#include "privauctiond/config.h"
#include "privauctiond/net/peer_mesh.h"

namespace privauctiond {

// Makes the service and registers it as `mesh`'s listener; call before mesh.Listen(). The mesh's
// fleet must be config.self_id plus config.peers. `io` runs the mesh and the service's timers;
// the mesh, io and log must outlive the service (call Shutdown, stop io, then destroy).
//
// `test_hooks` are for the test-only daemon binary (tests/fleet, privauctiond-test-cheat): the
// product's main never passes any, and no configuration reaches them.
struct DaemonTestHooks {
  privauction::TestCheat cheat;  // this daemon cheats in every auction it computes
};
std::unique_ptr<AuctionService> MakeFleetService(boost::asio::io_context& io, net::PeerMesh& mesh,
                                                 const DaemonConfig& config,
                                                 std::shared_ptr<spdlog::logger> log,
                                                 const DaemonTestHooks& test_hooks = {});

}  // namespace privauctiond
