// privauction-hostile: an authenticated fleet peer turned hostile, for the fleet tests (issue
// 23). It connects to real daemons with a fleet peer's real key and certificate (the real
// peer's daemon stopped) and runs one script against every target at once, one thread each:
//
//   attack  waits for a target's ready set, copies it, starts the auction itself if it is the
//           coordinator, echoes the target's set-up proposal, and once the session runs sends
//           one abort frame naming culprit 0x7fffffff (what crashed every daemon of a session
//           before); reports whether the target closed the link.
//   flood   --frames frames per target in phases: duplicates, distinct steps and sessions,
//           aborts for distinct sessions, heartbeats, full ready sets, declines, starts,
//           out-of-range aborts, far-future steps and malformed frames; reconnects whenever the
//           target closes the link.
//   fuzz    --streams random frame streams (1..8 frames each, RandomFrame) per target,
//           reconnecting whenever the target closes the link.
//
// Prints one JSON object with what was sent and how often each target closed the link. Bounded
// by --max-seconds. Test tool: never installed, never linked by the product.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "privauction/testkit/hostile_peer.h"
#include "privauction/wire.h"
#include "privauctiond/control_message.h"

namespace {

using privauction::AbortInfo;
using privauction::Bytes;
using privauction::StatusCode;
using privauction::testkit::HostilePeer;
using privauctiond::net::LinkFrame;
using privauctiond::net::LinkFrameType;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

struct Args {
  std::string id, cert, key, script = "fuzz";
  uint32_t index = 0;
  int parties = 3;
  std::vector<std::string> targets;
  uint64_t frames = 100000, streams = 10000, seed = 1;
  bool coordinator = false;
  int listen_port = 0;  // accept this many dialing daemons instead of dialing (--accept)
  int accept = 0;
  double max_seconds = 600;
};

struct TargetReport {
  std::string target;
  uint64_t connections = 0, closed = 0, frames = 0, streams = 0, bytes = 0;
  bool refused = false;
  std::string attack;  // attack: closed | open | no-ready | no-setup | refused
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class Runner {
 public:
  Runner(const Args& a, const std::string& target, uint64_t seed, int listen_fd = -1)
      : a_(a), rng_(seed), deadline_(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                        std::chrono::duration<double>(a.max_seconds))) {
    rep_.target = target;
    listen_fd_ = listen_fd;
    HostilePeer::Options o;
    o.cert_pem = ReadFile(a.cert);
    o.key_pem = ReadFile(a.key);
    o.peer_id = a.id;
    o.sender = a.index;
    if (listen_fd < 0) {
      const auto colon = target.rfind(':');
      o.host = target.substr(0, colon);
      o.port = static_cast<uint16_t>(std::stoi(target.substr(colon + 1)));
    }
    peer_ = std::make_unique<HostilePeer>(o);
  }

  bool TimeLeft() const { return Clock::now() < deadline_; }

  // Connects (retrying for a few seconds: the target may still be closing the last link).
  bool Reconnect() {
    peer_->Close();
    for (int i = 0; i < 50 && TimeLeft(); ++i) {
      // Accepting: the daemon dials again after a closed link (its dial back-off).
      if ((listen_fd_ >= 0 ? peer_->Accept(listen_fd_, 30000ms) : peer_->Connect(3000ms)).ok()) {
        ++rep_.connections;
        return true;
      }
      std::this_thread::sleep_for(100ms);
    }
    rep_.refused = rep_.connections == 0;
    return false;
  }

  // Writes `bytes` (frames concatenated); on a closed link reconnects (the frames are lost).
  bool Send(const Bytes& bytes, uint64_t frames) {
    if (!peer_->connected() && !Reconnect()) return false;
    rep_.frames += frames;
    rep_.bytes += bytes.size();
    if (peer_->Write(bytes)) return true;
    ++rep_.closed;  // the daemon closed the link (the write failed)
    return Reconnect();
  }

  // Reads what the target sent; a closed link is counted and reopened.
  void DrainOrReconnect() {
    if (peer_->Drain()) return;
    ++rep_.closed;
    Reconnect();
  }

  // Sends one frame that must close the link, and waits for the close.
  bool SendClosing(const Bytes& frame) {
    if (!Send(frame, 1)) return false;
    if (peer_->WaitClosed(3000ms)) {
      ++rep_.closed;
      peer_->Close();
    }
    return true;
  }

  Bytes Frame(LinkFrameType t, uint64_t session, uint64_t step, const Bytes& payload) {
    return privauctiond::net::EncodeLinkFrame(t, session, step, a_.index, payload.data(),
                                              payload.size());
  }

  // Every peer of the fleet (a start's participants).
  uint64_t AllParticipants() const {
    return a_.parties >= 64 ? ~uint64_t{0} : (uint64_t{1} << a_.parties) - 1;
  }

  void Attack(uint64_t session) {
    if (!Reconnect()) {
      rep_.attack = "refused";
      return;
    }
    auto ready = peer_->WaitFor(
        [](const LinkFrame& f) {
          if (f.type != LinkFrameType::kControl) return false;
          auto m = privauctiond::DecodeControl(f.payload);
          return m.ok() && std::holds_alternative<privauctiond::ReadyMessage>(*m) &&
                 !std::get<privauctiond::ReadyMessage>(*m).entries.empty();
        },
        60s);
    if (!ready) {
      rep_.attack = "no-ready";
      return;
    }
    const auto entry = std::get<privauctiond::ReadyMessage>(
                           *privauctiond::DecodeControl(ready->payload)).entries.front();
    (void)peer_->WriteFrame(LinkFrameType::kControl, 0, 0,
                            privauctiond::EncodeControl(privauctiond::ReadyMessage{{entry}}));
    if (a_.coordinator) {
      (void)peer_->WriteFrame(LinkFrameType::kControl, 0, 0,
                              privauctiond::EncodeControl(privauctiond::StartMessage{
                                  entry.auction, session, entry.tasks, entry.value_bits,
                                  entry.task_hash, 0, AllParticipants()}));
    }
    auto setup = peer_->WaitFor(
        [](const LinkFrame& f) { return f.type == LinkFrameType::kSetup; }, 60s);
    if (!setup) {
      rep_.attack = "no-setup";
      return;
    }
    // The proposal is the same on every party: echo it as ours, and take its session.
    const std::string text(setup->payload.begin(), setup->payload.end());
    const auto at = text.find("session=");
    const uint64_t s = at == std::string::npos ? session : std::stoull(text.substr(at + 8));
    (void)peer_->WriteFrame(LinkFrameType::kSetup, 0, privauctiond::net::kSetupStep,
                            setup->payload);
    (void)peer_->WaitFor(
        [&](const LinkFrame& f) { return f.type == LinkFrameType::kData && f.session == s; },
        1500ms);
    const Bytes abort =
        privauction::EncodeAbort(AbortInfo{s, 0, 0x7fffffff, StatusCode::kUnavailable,
                                           static_cast<int>(a_.index)});
    (void)peer_->WriteFrame(LinkFrameType::kAbort, s, 0, abort);
    rep_.frames += 4;
    rep_.attack = peer_->WaitClosed(10s) ? "closed" : "open";
    peer_->Close();
  }

  // Batches `count` frames made by `make(i)` into writes of about 256 frames.
  template <typename Make>
  void Phase(uint64_t count, Make make) {
    Bytes batch;
    uint64_t in_batch = 0;
    for (uint64_t i = 0; i < count && TimeLeft(); ++i) {
      Bytes f = make(i);
      batch.insert(batch.end(), f.begin(), f.end());
      if (++in_batch == 256 || i + 1 == count) {
        if (!Send(batch, in_batch)) return;
        batch.clear();
        in_batch = 0;
        DrainOrReconnect();
      }
    }
  }

  void Flood() {
    const uint64_t n = a_.frames;
    const int self = static_cast<int>(a_.index);
    auto u = [&](uint64_t k) { return std::uniform_int_distribution<uint64_t>(0, k - 1)(rng_); };
    Phase(n * 3 / 10, [&](uint64_t) { return Frame(LinkFrameType::kData, 7, 1, {}); });
    Phase(n / 10, [&](uint64_t i) { return Frame(LinkFrameType::kData, 7, 1 + i, {}); });
    Phase(std::min<uint64_t>(n / 100, 4000),
          [&](uint64_t i) { return Frame(LinkFrameType::kData, 1000 + i, 1, {}); });
    Phase(n * 3 / 10, [&](uint64_t i) {
      return Frame(LinkFrameType::kAbort, 1u << 20 | i, 0,
                   privauction::EncodeAbort(AbortInfo{0, u(100), self, StatusCode::kUnavailable, self}));
    });
    Phase(n / 5, [&](uint64_t) { return Frame(LinkFrameType::kHeartbeat, rng_(), rng_(), {}); });
    Phase(std::min<uint64_t>(n / 1000, 200), [&](uint64_t i) {
      privauctiond::ReadyMessage r;
      for (size_t k = 0; k < privauctiond::kMaxReadyEntries; ++k) {
        r.entries.push_back({"flood-" + std::to_string(i) + "-" + std::to_string(k), 65535, 16,
                             std::string(privauctiond::kTaskHashChars, 'a')});
      }
      return Frame(LinkFrameType::kControl, 0, 0, privauctiond::EncodeControl(r));
    });
    Phase(std::min<uint64_t>(n / 100, 2000), [&](uint64_t i) {
      return Frame(LinkFrameType::kControl, 0, 0,
                   privauctiond::EncodeControl(privauctiond::DeclineMessage{
                       "flood-" + std::to_string(i), 1 + u(1000)}));
    });
    Phase(std::min<uint64_t>(n / 100, 2000), [&](uint64_t i) {
      return Frame(LinkFrameType::kControl, 0, 0,
                   privauctiond::EncodeControl(privauctiond::StartMessage{
                       "flood-" + std::to_string(i), 1 + u(1u << 30), 3, 16,
                       std::string(privauctiond::kTaskHashChars, 'b'),
                       static_cast<int>(u(privauctiond::kMaxAttempts)), 1 + u(~uint64_t{0})}));
    });
    // One frame each that closes the link, then a reconnect.
    for (uint64_t i = 0; i < std::min<uint64_t>(n / 5000, 100) && TimeLeft(); ++i) {
      SendClosing(Frame(LinkFrameType::kAbort, 5, 0,
                        privauction::EncodeAbort(AbortInfo{5, 0, 0x7fffffff,
                                                           StatusCode::kUnavailable, self})));
      SendClosing(Frame(LinkFrameType::kData, 7, uint64_t{1} << 40, {}));
      Bytes bad = Frame(LinkFrameType::kData, 7, 1, {});
      bad[5] = 99;
      SendClosing(bad);
    }
  }

  void Fuzz() {
    auto u = [&](uint64_t k) { return std::uniform_int_distribution<uint64_t>(0, k - 1)(rng_); };
    Bytes batch;
    uint64_t frames = 0;
    for (uint64_t s = 0; s < a_.streams && TimeLeft(); ++s) {
      const uint64_t len = 1 + u(8);
      for (uint64_t k = 0; k < len; ++k) {
        Bytes f = privauction::testkit::RandomFrame(rng_, a_.index, a_.parties, 3);
        batch.insert(batch.end(), f.begin(), f.end());
      }
      frames += len;
      ++rep_.streams;
      if (rep_.streams % 16 == 0 || s + 1 == a_.streams) {
        if (!Send(batch, frames)) return;
        batch.clear();
        frames = 0;
        DrainOrReconnect();
      }
    }
  }

  TargetReport report() const { return rep_; }

 private:
  const Args& a_;
  std::mt19937_64 rng_;
  Clock::time_point deadline_;
  std::unique_ptr<HostilePeer> peer_;
  TargetReport rep_;
  int listen_fd_ = -1;
};

}  // namespace

int main(int argc, char** argv) {
  signal(SIGPIPE, SIG_IGN);
  Args a;
  CLI::App app{"privauction-hostile: an authenticated fleet peer turned hostile (tests only)"};
  app.add_option("--id", a.id, "the peer id its certificate names")->required();
  app.add_option("--index", a.index, "its party index (position in the sorted fleet ids)")
      ->required();
  app.add_option("--parties", a.parties, "peers in the fleet");
  app.add_option("--cert", a.cert, "its certificate (PEM)")->required();
  app.add_option("--key", a.key, "its private key (PEM)")->required();
  app.add_option("--target", a.targets, "HOST:PORT of a daemon's peer port");
  app.add_option("--listen", a.listen_port, "accept dialing daemons on 127.0.0.1:PORT");
  app.add_option("--accept", a.accept, "with --listen: how many daemons dial in (each a target)");
  app.add_option("--script", a.script, "attack | flood | fuzz")
      ->check(CLI::IsMember({"attack", "flood", "fuzz"}));
  app.add_option("--frames", a.frames, "flood: frames per target");
  app.add_option("--streams", a.streams, "fuzz: frame streams per target");
  app.add_option("--seed", a.seed, "seed of the frames (a test tool: fixed seeds are fine)");
  app.add_flag("--coordinator", a.coordinator, "attack: send the start (it is the coordinator)");
  app.add_option("--max-seconds", a.max_seconds, "stop after this long whatever is left");
  CLI11_PARSE(app, argc, argv);

  const auto t0 = Clock::now();
  int listen_fd = -1;
  if (a.listen_port > 0) {
    listen_fd = ::socket(AF_INET, SOCK_STREAM, 0);
    const int one = 1;
    setsockopt(listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(a.listen_port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::bind(listen_fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 ||
        ::listen(listen_fd, 64) != 0) {
      std::cerr << "cannot listen on port " << a.listen_port << "\n";
      return 1;
    }
    for (int i = 0; i < a.accept; ++i) a.targets.push_back("accepted-" + std::to_string(i));
  }
  std::vector<TargetReport> reports(a.targets.size());
  std::vector<std::thread> threads;
  const uint64_t session = 0x5eed0000ull + a.seed;
  for (size_t i = 0; i < a.targets.size(); ++i) {
    threads.emplace_back([&, i] {
      Runner r(a, a.targets[i], a.seed * 1000 + i, listen_fd);
      if (a.script == "attack") r.Attack(session);
      else if (a.script == "flood") r.Flood();
      else r.Fuzz();
      reports[i] = r.report();
    });
  }
  for (auto& t : threads) t.join();
  nlohmann::json out;
  out["script"] = a.script;
  out["seconds"] = std::chrono::duration<double>(Clock::now() - t0).count();
  uint64_t frames = 0, streams = 0;
  for (const auto& r : reports) {
    frames += r.frames;
    streams += r.streams;
    out["targets"].push_back({{"target", r.target}, {"connections", r.connections},
                              {"closed", r.closed}, {"frames", r.frames}, {"streams", r.streams},
                              {"bytes", r.bytes}, {"refused", r.refused}, {"attack", r.attack}});
  }
  out["frames"] = frames;
  out["streams"] = streams;
  std::cout << out.dump() << std::endl;
  return 0;
}
