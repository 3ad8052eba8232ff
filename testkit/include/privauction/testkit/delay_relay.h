// DelayRelay: a user-space TCP relay on 127.0.0.1 that emulates a Wi-Fi link between two
// endpoints (the kernel here has no netem). FOR TESTS AND THE SIMULATOR ONLY: never in a
// deployed daemon.
//
// The relay listens on an ephemeral loopback port; every connection accepted there is paired
// with a new connection to `target`, and bytes are forwarded both ways as raw TCP (for the mesh
// that is the TLS stream, which the relay never parses). Each chunk read from one side is
// stamped with a release time and written to the other side no earlier than that:
//
//   sent    = max(now, link free) + size / rate          (pacing; rate 0: no pacing)
//   release = max(sent + one_way_delay + U[0, jitter], release of the previous chunk)
//
// so jitter never reorders bytes within a direction. A chunk may get one random bit flipped
// (corrupt_probability) to exercise TLS integrity checks. When one side sends EOF, whatever is
// queued for the other side is flushed and then the other side's sending half is shut down
// (half-close is forwarded); a reset or write error closes the pair. If more than 8 MiB is
// queued in a direction, the relay stops reading from that side until the queue drains.
//
// Threading: the relay owns a single-threaded io_context run on a thread it owns; all
// connection state lives on that thread. Every public method may be called from any thread
// other than the relay's own (nothing of the relay runs user callbacks, so there is no such
// risk in practice). No method throws.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>

#include <boost/asio/ip/tcp.hpp>

#include "privauction/status.h"

namespace privauction::testkit {

struct RelayOptions {
  std::chrono::microseconds one_way_delay{0};  // added to every chunk, each direction
  // Extra uniform [0, jitter] per chunk; order is preserved (a chunk never leaves before the
  // previous one of the same direction).
  std::chrono::microseconds jitter{0};
  uint64_t rate_bytes_per_second = 0;  // 0: unlimited; else each direction is paced to this
  double corrupt_probability = 0;      // per forwarded chunk: flip one random bit
  uint64_t seed = 1;                   // for the jitter and corruption choices
};

struct RelayStats {
  uint64_t connections = 0;      // client connections accepted
  uint64_t bytes_forwarded = 0;  // bytes written out, both directions
  uint64_t chunks_corrupted = 0;
};

class DelayRelay {
 public:
  // Listens on 127.0.0.1, port 0 (ephemeral), forwarding every accepted connection to `target`
  // (connected to on accept; if that fails the client is closed). Starts the relay's thread.
  // InvalidArgument for negative delays or a probability outside [0, 1]; Unavailable if the
  // listening socket cannot be set up; Internal if the thread cannot be started.
  static privauction::Result<std::unique_ptr<DelayRelay>> Start(
      const boost::asio::ip::tcp::endpoint& target, const RelayOptions& options);

  DelayRelay(const DelayRelay&) = delete;
  DelayRelay& operator=(const DelayRelay&) = delete;
  ~DelayRelay();  // Stop()s and joins the thread.

  // The loopback port to dial instead of the target. Thread-safe (immutable).
  uint16_t port() const;

  // Resets every open connection, both sides (RST, queued bytes dropped), asynchronously but
  // promptly; connections accepted afterwards are forwarded as usual. Thread-safe.
  void Cut();

  // Replaces the options for chunks read afterwards; chunks already queued keep their release
  // times. Out-of-range values are clamped (negative delays to 0, the probability to [0, 1]); a
  // new seed reseeds the generator. Thread-safe.
  void SetOptions(const RelayOptions& options);

  // A snapshot of the counters. Thread-safe.
  RelayStats stats() const;

  // Closes the listener and every connection (queued bytes are dropped), stops the io_context
  // and joins the thread. Idempotent and thread-safe (a concurrent caller waits for the first
  // one to finish). After Stop, Cut and SetOptions do nothing and stats() stays readable.
  void Stop();

  class Impl;  // defined in delay_relay.cc

 private:
  explicit DelayRelay(std::unique_ptr<Impl> impl);

  std::unique_ptr<Impl> impl_;
};

}  // namespace privauction::testkit
