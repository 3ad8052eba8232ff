// A spdlog logger whose lines the daemon tests can read back and wait for.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/logger.h>
#include <spdlog/sinks/ringbuffer_sink.h>

namespace privauction::testkit {

struct CapturedLog {
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink =
      std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(4096);
  std::shared_ptr<spdlog::logger> logger = [this] {
    auto l = std::make_shared<spdlog::logger>("test", sink);
    l->set_level(spdlog::level::debug);
    return l;
  }();

  std::string Dump() const {
    std::string out;
    for (const auto& line : sink->last_formatted()) out += line;
    return out;
  }
  // Waits (at most `ms`) for one line that contains every needle.
  bool WaitFor(const std::vector<std::string>& needles, int ms = 5000) const {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (true) {
      for (const auto& line : sink->last_formatted()) {
        bool all = true;
        for (const auto& n : needles) all = all && line.find(n) != std::string::npos;
        if (all) return true;
      }
      if (std::chrono::steady_clock::now() >= until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
};

}  // namespace privauction::testkit
