// privauctiond: one robot's (or helper's) daemon of a privacy-preserving task-allocation fleet.
//
// A thin composition, in the manner of mavlink-router's main(): parse the command line, load the
// configuration, build the peer mesh, the auction service and the local API server on one
// io_context, tell systemd when ready, and run until SIGTERM. SIGHUP reloads what can change
// safely. Everything else lives in privauctiond_lib and privauctiond_net (doc/daemon.md).
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include <syslog.h>
#include <unistd.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <spdlog/spdlog.h>

#include "privauction/random.h"
#include "privauctiond/api_server.h"
#include "privauctiond/config.h"
#include "privauctiond/daemon_args.h"
#include "privauctiond/setup_check.h"
#include "privauctiond/fleet_service.h"
#include "privauctiond/logging.h"
#include "privauctiond/net/peer_mesh.h"
#include "privauctiond/net/tls_identity.h"
#include "privauctiond/notify.h"
#include "privauctiond/config_summary.h"

namespace privauctiond {
namespace {

namespace asio = boost::asio;
using privauction::Result;
using privauction::Status;

net::MeshOptions MeshOptionsFor(const DaemonConfig& c) {
  net::MeshOptions o;
  o.self_id = c.self_id;
  o.listen_host = c.listen_host;
  o.listen_port = c.listen_port;
  for (const PeerEntry& p : c.peers) o.peers.push_back({p.id, p.host, p.port});
  o.unlinked = UnlinkedPeers(c);
  o.timing.handshake_timeout = c.timeouts.handshake;
  o.timing.heartbeat_interval = c.timeouts.heartbeat;
  o.timing.dead_after = c.timeouts.dead_after;
  return o;
}

Result<std::shared_ptr<asio::ssl::context>> TlsFor(const DaemonConfig& c) {
  net::TlsCredentials cred;
  PA_ASSIGN_OR_RETURN(cred.ca_pem, net::ReadTextFile(c.ca_path));
  PA_ASSIGN_OR_RETURN(cred.cert_pem, net::ReadTextFile(c.cert_path));
  PA_ASSIGN_OR_RETURN(cred.key_pem, net::ReadTextFile(c.key_path));
  auto tls = net::MakeMeshTlsContext(cred);
  privauction::SecureWipe(cred.key_pem.data(), cred.key_pem.size());
  return tls;
}

Result<std::unique_ptr<ApiServer>> OpenApi(asio::io_context& io, AuctionService& service,
                                           const DaemonConfig& c,
                                           const std::shared_ptr<spdlog::logger>& log) {
  PA_ASSIGN_OR_RETURN(std::optional<int> fd, ActivatedApiSocket());
  if (fd) return ApiServer::Adopt(io, service, *fd, c.api, PrivauctiondVersion(), log);
  return ApiServer::Bind(io, service, c.api, PrivauctiondVersion(), log);
}

// SIGHUP: re-read the file; apply the log level and the timeouts, name what needs a restart.
void Reload(const std::string& path, DaemonConfig& current, AuctionService& service,
            spdlog::logger& log) {
  Result<DaemonConfig> next = LoadConfig(path);
  if (!next.ok()) {
    log.error("reload: {} (keeping the running configuration)", next.status().message());
    return;
  }
  if (Status s = SetLogLevel(log, next->log_level); !s.ok()) log.error("reload: {}", s.message());
  service.UpdateTimeouts(next->timeouts);
  const std::string not_applied = RestartOnlyChanges(current, *next);
  current.log_level = next->log_level;
  current.timeouts = next->timeouts;
  log.info("reload: log level {}, auction timeouts applied to the next auction{}",
           current.log_level,
           not_applied.empty() ? "" : "; not applied (restart to change): " + not_applied);
}

// Stops everything in order on SIGTERM: API, the auction (its clients read `aborted`), mesh.
// Shutdown waits for the worker, which may need the io thread, so it runs on its own thread.
void Stop(asio::io_context& io, Notifier& notifier, ApiServer& api, AuctionService& service,
          net::PeerMesh& mesh, spdlog::logger& log, std::thread& stopper) {
  log.info("stopping (SIGTERM)");
  notifier.Stopping();
  notifier.StopWatchdog();
  stopper = std::thread([&io, &api, &service, &mesh] {
    service.Shutdown();
    api.Stop();
    mesh.Stop();
    io.stop();
  });
}

// Exit statuses: kExitConfig (EX_CONFIG of sysexits.h) when the configuration, the certificates
// or the key are missing or unusable: restarting cannot help, so the unit does not restart on
// it (RestartPreventExitStatus=78) and a fresh install without certificates fails once, saying
// what to provision. 1 for anything else (a port in use, ...), which systemd restarts.
constexpr int kExitConfig = 78;

// Lines on stderr before the logger exists, each "privauctiond: LINE". When stderr is the
// journal (under the unit), each line starts with "<P>", which journald takes as its priority
// (SyslogLevelPrefix=, on by default), so that `journalctl -p warning` shows what stopped a
// start; on a terminal the lines are plain.
void Say(int priority, const std::string& text) {
  const bool journal = FdIsJournalStream(std::getenv("JOURNAL_STREAM"), 2);
  const std::string prefix = journal ? "<" + std::to_string(priority) + ">" : "";
  size_t begin = 0;
  while (begin <= text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    if (end > begin) {
      std::fprintf(stderr, "%sprivauctiond: %.*s\n", prefix.c_str(),
                   static_cast<int>(end - begin), text.data() + begin);
    }
    begin = end + 1;
  }
}

int Fatal(Notifier* notifier, spdlog::logger* log, const std::string& what, int code = 1) {
  if (log != nullptr) {
    log->critical("{}", what);
  } else {
    Say(LOG_ERR, what);
  }
  if (notifier != nullptr) notifier->Fatal(what, EINVAL);
  return code;
}

// The problems of CheckSetup, one line each, then what to do about them: for files that do not
// exist yet, the provisioning commands of this peer.
// The problems at priority err, the provisioning steps at notice.
int NotProvisioned(const DaemonConfig& config, const std::vector<std::string>& problems) {
  for (const std::string& p : problems) Say(LOG_ERR, p);
  Say(LOG_ERR, config.path + " is not usable as it is: provision this peer's certificate and "
                             "key from the fleet CA (privauctionctl cert request / cert sign; "
                             "README, \"Provision a fleet\") and name them in [tls]");
  for (const std::string& s : ProvisioningSteps(config)) Say(LOG_NOTICE, s);
  return kExitConfig;
}

#ifdef PRIVAUCTIOND_TEST_CHEAT_BUILD
// PRIVAUCTION_TEST_CHEAT = "PHASE:ROUND:DELTA" (PHASE input|mul|reshare|king|open|bits|output); unset:
// no cheat.
Status TestCheatFromEnvironment(privauction::TestCheat* cheat) {
  const char* env = std::getenv("PRIVAUCTION_TEST_CHEAT");
  if (env == nullptr) return Status::Ok();
  const std::string text(env);
  const size_t a = text.find(':'), b = text.find(':', a + 1);
  const std::optional<privauction::CheatPhase> phase =
      a == std::string::npos ? std::nullopt : privauction::CheatPhaseFromName(text.substr(0, a));
  if (!phase || b == std::string::npos) {
    return Status::InvalidArgument("PRIVAUCTION_TEST_CHEAT must be PHASE:ROUND:DELTA");
  }
  cheat->phase = *phase;
  try {
    cheat->occurrence = std::stoull(text.substr(a + 1, b - a - 1));
    cheat->delta = std::stoull(text.substr(b + 1));
  } catch (const std::exception&) {
    return Status::InvalidArgument("PRIVAUCTION_TEST_CHEAT: ROUND and DELTA must be numbers");
  }
  return Status::Ok();
}
#endif

int Run(const DaemonArgs& args) {
  Result<DaemonConfig> loaded = LoadConfig(args.config_path);
  if (!loaded.ok()) return Fatal(nullptr, nullptr, loaded.status().message(), kExitConfig);
  DaemonConfig config = std::move(*loaded);
  std::vector<std::string> problems = CheckSetup(config);
  if (args.check && ::geteuid() == 0) {
    // Root reads every file; the daemon under the unit reads as its own user.
    for (std::string& p : CheckUserAccess(config, kDaemonUser)) problems.push_back(std::move(p));
  }
  if (!problems.empty()) return NotProvisioned(config, problems);
  if (args.check) {
    std::printf("%s: configuration, certificate and key are usable\n", config.path.c_str());
    return 0;
  }
  LoggerOptions lo;
  lo.level = config.log_level;
  Result<std::shared_ptr<spdlog::logger>> made = MakeLogger(lo);
  if (!made.ok()) return Fatal(nullptr, nullptr, made.status().message());
  std::shared_ptr<spdlog::logger> log = *made;

  asio::io_context io(1);
  Notifier notifier(io, log);
  auto tls = TlsFor(config);
  if (!tls.ok()) return Fatal(&notifier, log.get(), tls.status().message());
  auto mesh = net::PeerMesh::Create(io, MeshOptionsFor(config), *tls, log);
  if (!mesh.ok()) return Fatal(&notifier, log.get(), mesh.status().message());
  DaemonTestHooks test_hooks;
#ifdef PRIVAUCTIOND_TEST_CHEAT_BUILD
  // The test-only binary privauctiond-test-cheat (tests/fleet): never installed, never built
  // into the package; PRIVAUCTION_TEST_CHEAT="PHASE:ROUND:DELTA" makes this daemon cheat.
  if (Status s = TestCheatFromEnvironment(&test_hooks.cheat); !s.ok()) {
    return Fatal(&notifier, log.get(), s.message());
  }
  log->warn("TEST BUILD: this daemon cheats ({}) - never deploy it",
               std::getenv("PRIVAUCTION_TEST_CHEAT") ? std::getenv("PRIVAUCTION_TEST_CHEAT")
                                                      : "no cheat set");
#endif
  std::unique_ptr<AuctionService> service =
      MakeFleetService(io, **mesh, config, log, test_hooks);
  if (Status s = (*mesh)->Listen(); !s.ok()) return Fatal(&notifier, log.get(), s.message());
  auto api = OpenApi(io, *service, config, log);
  if (!api.ok()) return Fatal(&notifier, log.get(), api.status().message());

  log->info("privauctiond {} starting: peer {} ({}), fleet of {}: {}; peers on {}:{}; API on {}",
            PrivauctiondVersion(), config.self_id, PeerRoleName(config.role),
            config.peers.size() + 1, FleetList(config), config.listen_host,
            (*mesh)->listen_port(), (*api)->path());
  if (const auto& c = config.auction.committee; !c.empty()) {
    const bool member = std::find(c.begin(), c.end(), config.self_id) != c.end();
    std::string ids;
    for (const auto& id : c) ids += (ids.empty() ? "" : ", ") + id;
    log->info("committee mode: {} compute; this peer is a {}", ids,
              member ? "member (links to every peer)"
                     : "client (deals its row to the members, links to them only)");
  }
  if (const std::string note = SecurityCostNote(config); !note.empty()) log->info("{}", note);
  service->SetChangeCallback([&io, &notifier, s = service.get()] {
    asio::post(io, [&notifier, s] { notifier.Status(SystemdStatusLine(s->Status())); });
  });
  (*api)->Start();
  (*mesh)->StartDialing();
  notifier.Ready();
  notifier.Status(SystemdStatusLine(service->Status()));
  notifier.StartWatchdog();

  std::thread stopper;
  asio::signal_set signals(io, SIGTERM, SIGINT, SIGHUP);
  std::function<void(const boost::system::error_code&, int)> on_signal =
      [&](const boost::system::error_code& ec, int sig) {
        if (ec) return;
        if (sig == SIGHUP) {
          notifier.Reloading();
          Reload(args.config_path, config, *service, *log);
          notifier.Ready();
          signals.async_wait(on_signal);
          return;
        }
        Stop(io, notifier, **api, *service, **mesh, *log, stopper);
      };
  signals.async_wait(on_signal);
  io.run();
  if (stopper.joinable()) stopper.join();
  // Let the closes that Stop() posted run (links, their TLS streams and the mesh hold each
  // other until then), bounded in time.
  signals.cancel();
  io.restart();
  io.run_for(std::chrono::milliseconds(500));
  log->info("stopped");
  return 0;
}

}  // namespace
}  // namespace privauctiond

int main(int argc, char** argv) {
  auto parsed = privauctiond::ParseDaemonArgs(argc, argv, privauctiond::PrivauctiondVersion());
  if (auto* exit = std::get_if<privauctiond::DaemonArgsExit>(&parsed)) {
    std::fputs(exit->out.c_str(), stdout);
    std::fputs(exit->err.c_str(), stderr);
    return exit->code;
  }
  return privauctiond::Run(std::get<privauctiond::DaemonArgs>(parsed));
}
