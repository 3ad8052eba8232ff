// privauctionctl: the robot-side and operator tool of privauctiond.
//
//   privauctionctl submit   --auction ID --values v1,v2,...|- [--tasks NAME,...] [--value-bits B]
//   privauctionctl withdraw --auction ID
//   privauctionctl result   --auction ID [--wait SECONDS] [--json]
//   privauctionctl watch    [--auction ID] [--for SECONDS] [--json]
//   privauctionctl status   [--json] [--config FILE]
//   privauctionctl fleet-init --dir DIR --robots N [--helpers H] [--committee C] [--base-port P]
//                             [--json]
//   privauctionctl cert init-ca --dir DIR
//   privauctionctl cert request --id ID --out DIR
//   privauctionctl cert sign --ca DIR --csr FILE --out FILE [--days N] [--id ID]
//
// The API commands take --socket PATH (default /run/privauctiond/api.sock, or
// $PRIVAUCTIOND_SOCKET) and --json, after the command or before it (`privauctionctl --socket
// PATH status`; the command's own win). Exit codes: 0 success, 1 failure (daemon unreachable, an error
// response, a file that cannot be written; the message on stderr says why), 2 usage (one line
// on stderr with the reason); `result` also 3 aborted and 4 still pending.
//
// When `status` cannot reach the daemon it says why under its "cannot connect" line
// (diagnose.h): the socket's group, or what the installed `privauctiond --check` finds in the
// configuration (--config, $PRIVAUCTIOND_CONFIG; the default one for the default socket).
// $PRIVAUCTIOND_DAEMON and $PRIVAUCTIOND_USER change which privauctiond runs the check, and as
// whom.
//
// Secrets: a robot's values are read from --values or, with `--values -`, from stdin (the
// command line of a process is visible to every local user: pipe them); they are sent to the
// daemon and never printed, not even in an error.
#include <unistd.h>

#include <chrono>
#include <functional>
#include <cstdio>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "api_client.h"
#include "ctl_format.h"
#include "diagnose.h"
#include "fleet_init.h"
#include "privauctiond/fleet_pki.h"
#include "privauctiond/net/tls_identity.h"
#include "values.h"

namespace privauctiond::ctl {
namespace {

using nlohmann::json;
using privauction::Result;
using privauction::Status;

constexpr const char* kDefaultSocket = "/run/privauctiond/api.sock";
constexpr const char* kDefaultConfig = "/etc/privauctiond/privauctiond.conf";  // the unit's
constexpr std::chrono::seconds kCallTimeout{30};
constexpr size_t kMaxStdinBytes = 1 << 20;

// A usage error found after CLI11's own checks: one line on stderr, exit 2.
int Usage(const std::string& command, const std::string& reason) {
  const std::string name = command.empty() ? "privauctionctl" : "privauctionctl " + command;
  std::cerr << name << ": " << reason << " (see " << name << " --help)\n";
  return kExitUsage;
}

int Fail(const std::string& command, const std::string& reason) {
  std::cerr << "privauctionctl " << command << ": " << reason << "\n";
  return kExitFailure;
}

// CLI11 check: "" when fine, else the reason.
std::string CheckAuctionId(const std::string& id) {
  const Status s = ValidateAuctionId(id);
  return s.ok() ? "" : s.message();
}
std::string CheckPeerId(const std::string& id) {
  const Status s = net::ValidatePeerId(id);
  return s.ok() ? "" : s.message();
}

struct ApiOptions {
  std::string socket = kDefaultSocket;
  bool json = false;
  CLI::Option* socket_option = nullptr;  // given on the command line (or the environment)?
};

// On a command, and on privauctionctl itself: `privauctionctl --socket S status` like
// `privauctionctl status --socket S` (the command's own wins when both are given).
void AddApiOptions(CLI::App* cmd, ApiOptions& o, bool prints_json = true) {
  o.socket_option = cmd->add_option("--socket", o.socket, "the daemon's API socket")
                        ->envname("PRIVAUCTIOND_SOCKET")
                        ->capture_default_str();
  if (prints_json) cmd->add_flag("--json", o.json, "print the daemon's answer as one JSON object");
}

// Global options given before the command fill what the command left unset.
void TakeGlobal(const ApiOptions& global, ApiOptions& o) {
  if (global.socket_option->count() > 0 && o.socket_option->count() == 0) o.socket = global.socket;
  o.json = o.json || global.json;
}

// One request, one response; an error response is returned as it is (ok false).
Result<json> Call(const ApiOptions& o, const json& request, std::chrono::seconds timeout) {
  PA_ASSIGN_OR_RETURN(ApiClient client, ApiClient::Connect(o.socket));
  return client.Call(request, timeout);
}

// Prints an error response ("refused: code: message") and, with --json, the response itself.
int Refused(const std::string& command, const ApiOptions& o, const json& response) {
  if (o.json) std::cout << response.dump() << "\n";
  return Fail(command, "the daemon refused: " + FormatError(response));
}

struct SubmitOptions {
  ApiOptions api;
  std::string auction;
  std::string values;
  std::string tasks;
  int value_bits = 0;  // 0: not sent (the fleet's value_bits)
};

Result<std::string> ReadStdin() {
  std::string text;
  char chunk[4096];
  for (;;) {
    const ssize_t n = read(STDIN_FILENO, chunk, sizeof(chunk));
    if (n == 0) return text;
    if (n < 0) return Status::Internal("cannot read the values from stdin");
    text.append(chunk, static_cast<size_t>(n));
    if (text.size() > kMaxStdinBytes) return Status::InvalidArgument("stdin holds more than 1 MiB");
  }
}

int RunSubmit(const SubmitOptions& o) {
  std::string text = o.values;
  if (o.values == "-") {
    Result<std::string> in = ReadStdin();
    if (!in.ok()) return Usage("submit", "--values -: " + in.status().message());
    text = std::move(in).value();
  }
  Result<std::vector<int64_t>> values = ParseValues(text);
  WipeSecret(text);
  if (!values.ok()) return Usage("submit", "--values: " + values.status().message());
  json request = {{"op", "submit"}, {"auction", o.auction}, {"values", *values}};
  if (!o.tasks.empty()) {
    Result<std::vector<std::string>> names = ParseTaskNames(o.tasks);
    if (!names.ok()) return Usage("submit", "--tasks: " + names.status().message());
    if (names->size() != values->size()) {
      return Usage("submit", "--tasks has " + std::to_string(names->size()) + " names for " +
                                 std::to_string(values->size()) + " values");
    }
    request["tasks"] = *names;
  }
  if (o.value_bits > 0) request["value_bits"] = o.value_bits;
  const size_t count = values->size();
  std::fill(values->begin(), values->end(), 0);
  Result<json> response = Call(o.api, request, kCallTimeout);
  request["values"] = json::array();
  if (!response.ok()) return Fail("submit", response.status().message());
  if (!response->value("ok", false)) return Refused("submit", o.api, *response);
  if (o.api.json) {
    std::cout << response->dump() << "\n";
  } else {
    std::cout << "auction " << o.auction << ": accepted (" << count << " values)\n";
  }
  return kExitOk;
}

struct AuctionOptions {
  ApiOptions api;
  std::string auction;
  int wait_s = 0;
};

int RunWithdraw(const AuctionOptions& o) {
  Result<json> response = Call(o.api, {{"op", "withdraw"}, {"auction", o.auction}}, kCallTimeout);
  if (!response.ok()) return Fail("withdraw", response.status().message());
  if (!response->value("ok", false)) return Refused("withdraw", o.api, *response);
  if (o.api.json) {
    std::cout << response->dump() << "\n";
  } else {
    std::cout << "auction " << o.auction << ": withdrawn\n";
  }
  return kExitOk;
}

int RunResult(const AuctionOptions& o) {
  const json request = {{"op", "result"}, {"auction", o.auction}, {"wait", o.wait_s}};
  Result<json> response = Call(o.api, request, std::chrono::seconds(o.wait_s) + kCallTimeout);
  if (!response.ok()) return Fail("result", response.status().message());
  if (!response->value("ok", false)) return Refused("result", o.api, *response);
  Result<ResultView> view = ViewResult(*response);
  if (!view.ok()) return Fail("result", view.status().message());
  if (o.api.json) {
    std::cout << ResultJson(*response).dump() << "\n";
  } else {
    std::cout << view->line << "\n";
  }
  return view->exit_code;
}

struct WatchOptions {
  ApiOptions api;
  std::string auction;  // empty: every auction
  int for_s = 0;        // 0: until the daemon closes the stream (or, with --auction, its result)
};

// Streams events, one line each (or the JSON objects). With --auction it ends after that
// auction's result, with `result`'s exit code; with --for after that many seconds (exit 0, or
// 4 if the auction watched is still pending).
int RunWatch(const WatchOptions& o) {
  json request = {{"op", "watch"}};
  if (!o.auction.empty()) request["auction"] = o.auction;
  Result<ApiClient> client = ApiClient::Connect(o.api.socket);
  if (!client.ok()) return Fail("watch", client.status().message());
  Result<json> first = client->Call(request, kCallTimeout);
  if (!first.ok()) return Fail("watch", first.status().message());
  if (!first->value("ok", false)) return Refused("watch", o.api, *first);
  const auto until = o.for_s > 0 ? std::chrono::steady_clock::now() + std::chrono::seconds(o.for_s)
                                 : std::chrono::steady_clock::time_point::max();
  while (true) {
    const auto left = until == std::chrono::steady_clock::time_point::max()
                          ? std::chrono::milliseconds(std::chrono::hours(24))
                          : std::chrono::duration_cast<std::chrono::milliseconds>(
                                until - std::chrono::steady_clock::now());
    if (left.count() <= 0) return o.auction.empty() ? kExitOk : kExitPending;
    Result<json> event = client->Next(left);
    if (!event.ok()) {
      if (event.status().code() == privauction::StatusCode::kDeadlineExceeded) continue;
      return Fail("watch", event.status().message());
    }
    if (!event->value("ok", false)) return Refused("watch", o.api, *event);
    Result<ResultView> view = ViewEvent(*event);
    if (!view.ok()) return Fail("watch", view.status().message());
    if (o.api.json) {
      std::cout << event->dump() << std::endl;
    } else {
      std::cout << view->line << std::endl;
    }
    if (!o.auction.empty() && event->value("event", "") == "result") return view->exit_code;
  }
}

struct StatusOptions {
  ApiOptions api;
  std::string config;  // for the diagnosis; empty: the default config for the default socket
};

// The daemon cannot be reached: the failure, then why and what to do (stderr, exit 1).
int Unreachable(const StatusOptions& o, const Status& failure, bool connected) {
  DiagnoseOptions d;
  d.socket = o.api.socket;
  d.connected = connected;
  d.config = o.config.empty() && o.api.socket == kDefaultSocket ? kDefaultConfig : o.config;
  d.daemon = InstalledDaemon();
  d.daemon_user = DaemonUser();
  const int code = Fail("status", failure.message());
  for (const std::string& line : DiagnoseUnreachable(d)) std::cerr << line << "\n";
  return code;
}

// The status request; `connected` is set once the socket accepts. A socket that systemd holds
// accepts even while the daemon cannot start: then no answer comes, or the connection is reset
// when systemd gives up.
Result<json> CallStatus(const std::string& socket, bool& connected) {
  PA_ASSIGN_OR_RETURN(ApiClient client, ApiClient::Connect(socket));
  connected = true;
  return client.Call({{"op", "status"}}, kCallTimeout);
}

bool CannotReach(const Status& s) {
  return s.code() == privauction::StatusCode::kUnavailable ||
         s.code() == privauction::StatusCode::kDeadlineExceeded;
}

int RunStatus(const StatusOptions& s) {
  const ApiOptions& o = s.api;
  bool connected = false;
  Result<json> response = CallStatus(o.socket, connected);
  if (!response.ok() && CannotReach(response.status())) {
    return Unreachable(s, response.status(), connected);
  }
  if (!response.ok()) return Fail("status", response.status().message());
  if (!response->value("ok", false)) return Refused("status", o, *response);
  if (o.json) {
    std::cout << response->dump() << "\n";
    return kExitOk;
  }
  Result<std::string> text = FormatStatus(*response);
  if (!text.ok()) return Fail("status", text.status().message());
  std::cout << *text;
  return kExitOk;
}

struct FleetInitCli {
  FleetInitOptions fleet;
  bool json = false;
};

int RunFleetInit(const FleetInitCli& o) {
  if (Result<std::vector<FleetPeer>> plan = PlanFleet(o.fleet); !plan.ok()) {
    return Usage("fleet-init", plan.status().message());
  }
  Result<std::vector<FleetPeer>> peers = InitFleet(o.fleet);
  if (!peers.ok()) return Fail("fleet-init", peers.status().message());
  if (o.json) {
    json out = {{"ca", std::filesystem::path(peers->front().dir).parent_path().string() + "/ca"},
                {"peers", json::array()}};
    for (const FleetPeer& p : *peers) {
      out["peers"].push_back({{"id", p.id}, {"role", p.role}, {"config", p.config},
                              {"socket", p.socket}, {"listen", p.listen},
                              {"committee", p.committee}});
    }
    std::cout << out.dump() << "\n";
  } else {
    for (const FleetPeer& p : *peers) std::cout << p.id << " " << p.config << " " << p.socket << "\n";
  }
  return kExitOk;
}

struct CertOptions {
  std::string dir;    // init-ca --dir, request --out, sign --ca
  std::string id;     // request --id, sign --id
  std::string name = "privauctiond fleet CA";
  std::string csr;    // sign --csr
  std::string out;    // sign --out
  int days = 365;
  bool force = false;
  bool json = false;
};

int RunInitCa(const CertOptions& o) {
  Result<FleetCa> ca = FleetCa::Create(o.name);
  if (!ca.ok()) return Usage("cert init-ca", ca.status().message());
  if (Status s = ca->Save(o.dir); !s.ok()) return Fail("cert init-ca", s.message());
  if (o.json) {
    std::cout << json{{"certificate", o.dir + "/ca.pem"}, {"key", o.dir + "/ca.key"}}.dump() << "\n";
  } else {
    std::cout << "fleet CA written: " << o.dir << "/ca.pem (give it to every peer), " << o.dir
              << "/ca.key (keep it here, private)\n";
  }
  return kExitOk;
}

int RunRequest(const CertOptions& o) {
  Result<CertificateRequest> req = MakeCertificateRequest(o.id);
  if (!req.ok()) return Fail("cert request", req.status().message());
  const std::string key_path = o.dir + "/" + o.id + ".key";
  const std::string csr_path = o.dir + "/" + o.id + ".csr";
  Status s = EnsurePrivateDirectory(o.dir);
  if (s.ok()) {
    s = WritePemFile(key_path, req->key_pem, FileSecrecy::kSecret,
                     o.force ? Replace::kYes : Replace::kNo);
  }
  WipeSecret(req->key_pem);
  if (s.ok()) s = WritePemFile(csr_path, req->csr_pem, FileSecrecy::kPublic);
  if (!s.ok()) return Fail("cert request", s.message() + (o.force ? "" : " (--force replaces it)"));
  if (o.json) {
    std::cout << json{{"id", o.id}, {"key", key_path}, {"csr", csr_path}}.dump() << "\n";
  } else {
    std::cout << "key " << key_path << " (stays here), request " << csr_path
              << ": have the fleet CA sign the request, install the certificate as " << o.dir
              << "/" << o.id << ".pem\n";
  }
  return kExitOk;
}

int RunSign(const CertOptions& o) {
  Result<FleetCa> ca = FleetCa::Load(o.dir);
  if (!ca.ok()) return Fail("cert sign", ca.status().message());
  Result<std::string> csr = net::ReadTextFile(o.csr);
  if (!csr.ok()) return Fail("cert sign", csr.status().message());
  std::string id;
  Result<std::string> cert = ca->SignRequest(*csr, o.days, o.id, &id);
  if (!cert.ok()) return Fail("cert sign", o.csr + ": " + cert.status().message());
  const Status s = WritePemFile(o.out, *cert, FileSecrecy::kPublic,
                                o.force ? Replace::kYes : Replace::kNo);
  if (!s.ok()) return Fail("cert sign", s.message() + (o.force ? "" : " (--force replaces it)"));
  if (o.json) {
    std::cout << json{{"id", id}, {"certificate", o.out}, {"days", o.days}}.dump() << "\n";
  } else {
    std::cout << "signed " << id << " for " << o.days << " days: " << o.out << "\n";
  }
  return kExitOk;
}

// Every command's options, filled by CLI11.
struct Cli {
  ApiOptions global;  // --socket and --json before the command
  SubmitOptions submit;
  AuctionOptions withdraw;
  AuctionOptions result;
  WatchOptions watch;
  StatusOptions status;
  FleetInitCli fleet;
  CertOptions cert;
};

void AddApiCommands(CLI::App& app, Cli& c) {
  CLI::App* submit = app.add_subcommand("submit", "submit this robot's valuation row for an auction");
  submit->add_option("--auction", c.submit.auction, "auction id: 1-64 of [A-Za-z0-9._-]")
      ->required()
      ->check(CheckAuctionId);
  submit->add_option("--values", c.submit.values,
                     "integers v1,v2,... one per task, or - to read them from stdin (safer: "
                     "a command line is visible to other local users)")
      ->required();
  submit->add_option("--tasks", c.submit.tasks, "task names NAME,... one per value");
  submit->add_option("--value-bits", c.submit.value_bits,
                     "this auction's value range: values in [-2^(B-1), 2^(B-1)); every robot of "
                     "the auction gives the same B (default: the fleet's value_bits, the ceiling)")
      ->check(CLI::Range(2, 40));
  AddApiOptions(submit, c.submit.api);

  CLI::App* withdraw = app.add_subcommand("withdraw", "take a submission back before it starts");
  withdraw->add_option("--auction", c.withdraw.auction, "auction id")->required()->check(CheckAuctionId);
  AddApiOptions(withdraw, c.withdraw.api);

  CLI::App* result = app.add_subcommand(
      "result", "this robot's own result; exit 0 assigned or unassigned, 3 aborted, 4 pending");
  result->add_option("--auction", c.result.auction, "auction id")->required()->check(CheckAuctionId);
  result->add_option("--wait", c.result.wait_s, "wait up to SECONDS for the auction to end")
      ->check(CLI::Range(0, 3600))
      ->capture_default_str();
  AddApiOptions(result, c.result.api);

  CLI::App* watch = app.add_subcommand(
      "watch", "this robot's auction events as they happen (submitted, started, retried, "
               "result); with --auction, until its result (exit codes as result)");
  watch->add_option("--auction", c.watch.auction, "only this auction, until its result")
      ->check(CheckAuctionId);
  watch->add_option("--for", c.watch.for_s, "stop after SECONDS (exit 0; 4 if --auction is "
                                             "still pending)")
      ->check(CLI::Range(1, 86400));
  AddApiOptions(watch, c.watch.api);
  CLI::App* status = app.add_subcommand("status", "peers, links, auctions, last auction's figures");
  AddApiOptions(status, c.status.api);
  status->add_option("--config", c.status.config,
                     "when the daemon cannot be reached, check this configuration with "
                     "privauctiond --check (default: " + std::string(kDefaultConfig) +
                         " for the default socket)")
      ->envname("PRIVAUCTIOND_CONFIG");
}

void AddFleetCommands(CLI::App& app, Cli& c) {
  CLI::App* fleet = app.add_subcommand(
      "fleet-init", "a test fleet on 127.0.0.1: CA, keys, certificates, configs; prints "
                    "'<peer-id> <config> <socket>' per peer");
  fleet->add_option("--dir", c.fleet.fleet.dir, "a new (or empty) directory")->required();
  fleet->add_option("--robots", c.fleet.fleet.robots, "number of robots")
      ->required()
      ->check(CLI::Range(1, 256));
  fleet->add_option("--helpers", c.fleet.fleet.helpers, "number of compute-only helper peers")
      ->check(CLI::Range(0, 64))
      ->capture_default_str();
  fleet->add_option("--committee", c.fleet.fleet.committee,
                    "committee mode: C peers compute (the helpers, then robot-01, ...); the "
                    "other robots only deal their rows and receive their tasks")
      ->check(CLI::Range(3, 320));
  fleet->add_option("--base-port", c.fleet.fleet.base_port, "peer k listens on base-port + k")
      ->check(CLI::Range(1, 65535))
      ->capture_default_str();
  fleet->add_option("--log-level", c.fleet.fleet.log_level, "[log] level of the configs")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}))
      ->capture_default_str();
  fleet->add_flag("--json", c.fleet.json, "print one JSON object instead of lines");

  CLI::App* cert = app.add_subcommand("cert", "fleet certificates for real fleets");
  cert->require_subcommand(1);
  CLI::App* init_ca = cert->add_subcommand("init-ca", "make a fleet CA in DIR (ca.pem, ca.key)");
  init_ca->add_option("--dir", c.cert.dir, "the CA's directory (made 0700)")->required();
  init_ca->add_option("--name", c.cert.name, "the CA's subject CN")->capture_default_str();
  init_ca->add_flag("--json", c.cert.json, "print the paths as JSON");
  CLI::App* request = cert->add_subcommand(
      "request", "on a robot: a new key (0600) and a certificate request for its peer id");
  request->add_option("--id", c.cert.id, "this peer's id")->required()->check(CheckPeerId);
  request->add_option("--out", c.cert.dir, "where ID.key and ID.csr go")->required();
  request->add_flag("--force", c.cert.force, "replace an existing key");
  request->add_flag("--json", c.cert.json, "print the paths as JSON");
  CLI::App* sign = cert->add_subcommand("sign", "on the CA host: sign a peer's request");
  sign->add_option("--ca", c.cert.dir, "the CA's directory (ca.pem, ca.key)")->required();
  sign->add_option("--csr", c.cert.csr, "the peer's request (PEM)")->required();
  sign->add_option("--out", c.cert.out, "where the certificate goes")->required();
  sign->add_option("--days", c.cert.days, "validity in days")
      ->check(CLI::Range(1, kMaxCertValidDays))
      ->capture_default_str();
  sign->add_option("--id", c.cert.id, "sign only if the request names this id")->check(CheckPeerId);
  sign->add_flag("--force", c.cert.force, "replace an existing certificate file");
  sign->add_flag("--json", c.cert.json, "print the outcome as JSON");
}

// The name of the deepest subcommand CLI11 has seen, for messages ("cert sign").
std::string CommandName(const CLI::App& app) {
  std::string name;
  const CLI::App* at = &app;
  while (!at->get_subcommands().empty()) {
    at = at->get_subcommands().front();
    name += (name.empty() ? "" : " ") + at->get_name();
  }
  return name;
}

int Dispatch(const CLI::App& app, const Cli& c) {
  const std::string command = CommandName(app);
  if (command == "submit") return RunSubmit(c.submit);
  if (command == "withdraw") return RunWithdraw(c.withdraw);
  if (command == "result") return RunResult(c.result);
  if (command == "status") return RunStatus(c.status);
  if (command == "watch") return RunWatch(c.watch);
  if (command == "fleet-init") return RunFleetInit(c.fleet);
  if (command == "cert init-ca") return RunInitCa(c.cert);
  if (command == "cert request") return RunRequest(c.cert);
  if (command == "cert sign") return RunSign(c.cert);
  return Usage(command, "unknown command");
}

int Main(int argc, char** argv) {
  CLI::App app{"privauctionctl: submit to and read from privauctiond, provision fleets",
               "privauctionctl"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "privauctionctl " PRIVAUCTIOND_VERSION);
  app.footer("Exit codes: 0 success, 1 failure, 2 usage; result: 3 aborted, 4 pending.\n");
  Cli cli;
  AddApiOptions(&app, cli.global);
  AddApiCommands(app, cli);
  AddFleetCommands(app, cli);
  if (argc > 1 && argv[1][0] != '-') {
    const std::string first = argv[1];
    bool known = false;
    const std::function<bool(CLI::App*)> all;
    for (const CLI::App* sub : app.get_subcommands(all)) known = known || sub->get_name() == first;
    if (!known) return Usage("", "unknown command '" + first + "'");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::string reason = e.what();
    for (char& ch : reason) {
      if (ch == '\n') ch = ' ';
    }
    return Usage(CommandName(app), reason);
  }
  for (ApiOptions* o :
       {&cli.submit.api, &cli.withdraw.api, &cli.result.api, &cli.watch.api, &cli.status.api}) {
    TakeGlobal(cli.global, *o);
  }
  return Dispatch(app, cli);
}

}  // namespace
}  // namespace privauctiond::ctl

int main(int argc, char** argv) { return privauctiond::ctl::Main(argc, argv); }
