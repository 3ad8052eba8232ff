#include "privauction/testkit/delay_relay.h"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <future>
#include <memory>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>

namespace privauctiond::net {
namespace {

using namespace privauction::testkit;  // throwaway PKI, relays, log capture

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using boost::system::error_code;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

constexpr milliseconds kIoTimeout(10'000);

// A plain TCP echo server on 127.0.0.1:0, run on its own thread.
class EchoServer {
 public:
  EchoServer() : acceptor_(io_) {
    const tcp::endpoint local(asio::ip::address_v4::loopback(), 0);
    error_code ec;
    acceptor_.open(local.protocol(), ec);
    if (!ec) acceptor_.bind(local, ec);
    if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
    if (!ec) endpoint_ = acceptor_.local_endpoint(ec);
    EXPECT_FALSE(ec) << ec.message();
    Accept();
    thread_ = std::thread([this] { io_.run(); });
  }
  ~EchoServer() {
    io_.stop();
    thread_.join();
  }
  const tcp::endpoint& endpoint() const { return endpoint_; }

 private:
  struct Session : std::enable_shared_from_this<Session> {
    explicit Session(tcp::socket s) : socket(std::move(s)) {}
    void Read() {
      socket.async_read_some(asio::buffer(buffer),
                             [self = shared_from_this()](const error_code& ec, size_t n) {
                               if (ec) return;
                               asio::async_write(self->socket, asio::buffer(self->buffer.data(), n),
                                                 [self](const error_code& wec, size_t) {
                                                   if (!wec) self->Read();
                                                 });
                             });
    }
    tcp::socket socket;
    std::array<uint8_t, 16 * 1024> buffer{};
  };

  void Accept() {
    acceptor_.async_accept([this](const error_code& ec, tcp::socket socket) {
      if (ec) return;
      std::make_shared<Session>(std::move(socket))->Read();
      Accept();
    });
  }

  asio::io_context io_;
  tcp::acceptor acceptor_;
  tcp::endpoint endpoint_;
  std::thread thread_;
};

// A client driven from the test thread; every operation has a deadline.
class Client {
 public:
  Client() : socket_(io_) {}

  error_code Connect(uint16_t port) {
    error_code result;
    bool done = false;
    socket_.async_connect(tcp::endpoint(asio::ip::address_v4::loopback(), port),
                          [&](const error_code& ec) {
                            result = ec;
                            done = true;
                          });
    if (!RunUntil([&] { return done; }, kIoTimeout)) return asio::error::timed_out;
    error_code ignored;
    socket_.set_option(tcp::no_delay(true), ignored);
    return result;
  }

  // Writes `out` while reading `in_size` bytes into `in`, concurrently. Returns the first error
  // or timed_out.
  error_code Exchange(const std::vector<uint8_t>& out, std::vector<uint8_t>* in, size_t in_size,
                      milliseconds timeout = kIoTimeout) {
    std::vector<uint8_t> scratch;
    if (in == nullptr) in = &scratch;
    in->assign(in_size, 0);
    error_code result;
    int pending = 2;
    auto done = [&](const error_code& ec, size_t) {
      if (ec && !result) result = ec;
      --pending;
    };
    asio::async_write(socket_, asio::buffer(out), done);
    asio::async_read(socket_, asio::buffer(*in), done);
    if (!RunUntil([&] { return pending == 0; }, timeout)) return asio::error::timed_out;
    return result;
  }

  error_code Write(const std::vector<uint8_t>& out) { return Exchange(out, nullptr, 0); }
  error_code ShutdownSend() {
    error_code ec;
    socket_.shutdown(tcp::socket::shutdown_send, ec);
    return ec;
  }
  error_code Read(size_t size, std::vector<uint8_t>* in, milliseconds timeout = kIoTimeout) {
    return Exchange({}, in, size, timeout);
  }

 private:
  // Runs the handlers until `done()` or the timeout; on timeout, closes the socket and drains
  // the aborted handlers (they refer to the caller's locals).
  template <typename Done>
  bool RunUntil(Done done, milliseconds timeout) {
    io_.restart();
    const Clock::time_point deadline = Clock::now() + timeout;
    while (!done() && !io_.stopped()) {
      const Clock::time_point now = Clock::now();
      if (now >= deadline) break;
      io_.run_one_for(deadline - now);
    }
    if (done()) return true;
    error_code ignored;
    socket_.close(ignored);
    io_.restart();
    io_.run();
    return false;
  }

  asio::io_context io_;
  tcp::socket socket_;
};

std::vector<uint8_t> Pattern(size_t size, uint32_t salt) {
  std::vector<uint8_t> data(size);
  for (size_t i = 0; i < size; ++i)
    data[i] = static_cast<uint8_t>((i * 131 + salt + i / 251) & 0xff);
  return data;
}

std::unique_ptr<DelayRelay> StartRelay(const EchoServer& server, const RelayOptions& options) {
  auto relay = DelayRelay::Start(server.endpoint(), options);
  EXPECT_TRUE(relay.ok()) << relay.status().ToString();
  if (!relay.ok()) return nullptr;
  EXPECT_NE((*relay)->port(), 0);
  return std::move(relay).value();
}

TEST(DelayRelayTest, PassesBytesUnchanged) {
  EchoServer server;
  auto relay = StartRelay(server, RelayOptions{});
  ASSERT_NE(relay, nullptr);
  Client client;
  ASSERT_FALSE(client.Connect(relay->port()));
  const std::vector<uint8_t> sent = Pattern(1 << 20, 7);
  std::vector<uint8_t> received;
  const error_code ec = client.Exchange(sent, &received, sent.size());
  ASSERT_FALSE(ec) << ec.message();
  EXPECT_TRUE(received == sent);
  // The relay counts a write when its completion handler runs, which may be just after the
  // client has read the bytes: poll briefly.
  const Clock::time_point deadline = Clock::now() + milliseconds(2000);
  while (relay->stats().bytes_forwarded < 2 * sent.size() && Clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(1));
  }
  const RelayStats stats = relay->stats();
  EXPECT_EQ(stats.connections, 1u);
  EXPECT_EQ(stats.bytes_forwarded, 2u * sent.size());
  EXPECT_EQ(stats.chunks_corrupted, 0u);
}

TEST(DelayRelayTest, AddsOneWayDelayEachDirection) {
  EchoServer server;
  RelayOptions options;
  options.one_way_delay = milliseconds(20);
  auto relay = StartRelay(server, options);
  ASSERT_NE(relay, nullptr);
  Client client;
  ASSERT_FALSE(client.Connect(relay->port()));
  // The request crosses the relay once (+20 ms) and so does the echo (+20 ms).
  for (int i = 0; i < 5; ++i) {
    const std::vector<uint8_t> ping = {static_cast<uint8_t>(i)};
    std::vector<uint8_t> pong;
    const Clock::time_point start = Clock::now();
    ASSERT_FALSE(client.Exchange(ping, &pong, 1));
    const auto rtt = Clock::now() - start;
    EXPECT_EQ(pong, ping);
    EXPECT_GE(rtt, milliseconds(38)) << "round trip " << i;
  }
}

TEST(DelayRelayTest, JitterPreservesOrder) {
  EchoServer server;
  RelayOptions options;
  options.jitter = milliseconds(2);
  options.seed = 42;
  auto relay = StartRelay(server, options);
  ASSERT_NE(relay, nullptr);
  Client client;
  ASSERT_FALSE(client.Connect(relay->port()));
  constexpr uint32_t kMessages = 2000;
  std::vector<uint8_t> all;
  for (uint32_t i = 0; i < kMessages; ++i) {
    const std::vector<uint8_t> message = {static_cast<uint8_t>(i >> 24),
                                          static_cast<uint8_t>(i >> 16),
                                          static_cast<uint8_t>(i >> 8), static_cast<uint8_t>(i)};
    ASSERT_FALSE(client.Write(message));  // one send each, so the relay sees many chunks
    if (i % 50 == 49) std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  std::vector<uint8_t> received;
  ASSERT_FALSE(client.Read(4 * kMessages, &received));
  for (uint32_t i = 0; i < kMessages; ++i) {
    const uint32_t got = uint32_t{received[4 * i]} << 24 | uint32_t{received[4 * i + 1]} << 16 |
                         uint32_t{received[4 * i + 2]} << 8 | uint32_t{received[4 * i + 3]};
    ASSERT_EQ(got, i) << "message " << i << " out of order";
  }
}

TEST(DelayRelayTest, CorruptionFlipsBits) {
  EchoServer server;
  RelayOptions options;
  options.corrupt_probability = 1;
  auto relay = StartRelay(server, options);
  ASSERT_NE(relay, nullptr);
  Client client;
  ASSERT_FALSE(client.Connect(relay->port()));
  // Each direction flips a bit per chunk; two flips cancelling out exactly is very unlikely, and
  // a few rounds make it negligible.
  bool changed = false;
  for (int round = 0; round < 3 && !changed; ++round) {
    const std::vector<uint8_t> sent = Pattern(64 * 1024, round);
    std::vector<uint8_t> received;
    ASSERT_FALSE(client.Exchange(sent, &received, sent.size()));
    changed = received != sent;
  }
  EXPECT_TRUE(changed);
  EXPECT_GT(relay->stats().chunks_corrupted, 0u);

  // Back to clean forwarding for chunks read afterwards.
  relay->SetOptions(RelayOptions{});
  const std::vector<uint8_t> sent = Pattern(1000, 99);
  std::vector<uint8_t> received;
  ASSERT_FALSE(client.Exchange(sent, &received, sent.size()));
  EXPECT_TRUE(received == sent);
}

TEST(DelayRelayTest, RateLimitPacesTraffic) {
  EchoServer server;
  RelayOptions options;
  options.rate_bytes_per_second = 1'000'000;
  auto relay = StartRelay(server, options);
  ASSERT_NE(relay, nullptr);
  Client client;
  ASSERT_FALSE(client.Connect(relay->port()));
  // 200 kB at 1 MB/s takes >= 0.2 s each way; pipelined, the echo ends >= ~0.2 s later.
  const std::vector<uint8_t> sent = Pattern(200'000, 3);
  std::vector<uint8_t> received;
  const Clock::time_point start = Clock::now();
  ASSERT_FALSE(client.Exchange(sent, &received, sent.size()));
  EXPECT_GE(Clock::now() - start, milliseconds(190));
  EXPECT_TRUE(received == sent);
}

TEST(DelayRelayTest, ForwardsHalfCloseAfterFlushing) {
  EchoServer server;
  RelayOptions options;
  options.one_way_delay = milliseconds(5);
  auto relay = StartRelay(server, options);
  ASSERT_NE(relay, nullptr);
  Client client;
  ASSERT_FALSE(client.Connect(relay->port()));
  const std::vector<uint8_t> sent = Pattern(300'000, 5);
  ASSERT_FALSE(client.Write(sent));
  ASSERT_FALSE(client.ShutdownSend());  // the server sees EOF only after every byte
  std::vector<uint8_t> received;
  ASSERT_FALSE(client.Read(sent.size(), &received));
  EXPECT_TRUE(received == sent);
  // The echo server closes on EOF; the relay forwards that as EOF once the echo is flushed.
  const error_code ec = client.Read(1, &received, milliseconds(2000));
  EXPECT_EQ(ec, asio::error::eof) << ec.message();
}

TEST(DelayRelayTest, CutResetsOpenConnections) {
  EchoServer server;
  auto relay = StartRelay(server, RelayOptions{});
  ASSERT_NE(relay, nullptr);
  Client client;
  ASSERT_FALSE(client.Connect(relay->port()));
  std::vector<uint8_t> pong;
  ASSERT_FALSE(client.Exchange({1, 2, 3}, &pong, 3));  // the pair is fully connected now

  relay->Cut();
  const error_code ec = client.Read(1, &pong, milliseconds(2000));
  EXPECT_TRUE(ec);
  EXPECT_NE(ec, asio::error::timed_out) << "read did not fail within 2 s after Cut()";

  // New connections are still forwarded.
  Client again;
  ASSERT_FALSE(again.Connect(relay->port()));
  ASSERT_FALSE(again.Exchange({4, 5}, &pong, 2));
  EXPECT_EQ(pong, (std::vector<uint8_t>{4, 5}));
  EXPECT_EQ(relay->stats().connections, 2u);
}

TEST(DelayRelayTest, StopWithOpenConnectionsReturns) {
  EchoServer server;
  RelayOptions options;
  options.one_way_delay = milliseconds(100);
  auto relay = StartRelay(server, options);
  ASSERT_NE(relay, nullptr);
  std::array<Client, 3> clients;
  for (Client& client : clients) {
    ASSERT_FALSE(client.Connect(relay->port()));
    ASSERT_FALSE(client.Exchange({9}, nullptr, 1));
    ASSERT_FALSE(client.Write(Pattern(100'000, 1)));  // left queued in the relay
  }
  // Stop and destroy on another thread so that a hang fails the test instead of blocking it.
  std::future<void> stopped = std::async(std::launch::async, [&relay] {
    relay->Stop();
    relay->Stop();  // idempotent
    relay.reset();
  });
  if (stopped.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    ADD_FAILURE() << "Stop()/~DelayRelay() did not return within 10 s";
    std::_Exit(1);  // the future's destructor would block forever
  }
  for (Client& client : clients) {
    std::vector<uint8_t> in;
    const error_code ec = client.Read(200'001, &in, milliseconds(2000));
    EXPECT_TRUE(ec);
    EXPECT_NE(ec, asio::error::timed_out);
  }
}

TEST(DelayRelayTest, RejectsInvalidOptions) {
  RelayOptions options;
  options.corrupt_probability = 1.5;
  EXPECT_FALSE(DelayRelay::Start(tcp::endpoint(asio::ip::address_v4::loopback(), 1), options).ok());
  options = RelayOptions{};
  options.one_way_delay = milliseconds(-1);
  EXPECT_FALSE(DelayRelay::Start(tcp::endpoint(asio::ip::address_v4::loopback(), 1), options).ok());
}

}  // namespace
}  // namespace privauctiond::net
