// The names an auction carries, with one rule each that the API, the service, the control
// messages and privauctionctl share (doc/api.md, "Auction ids and task names").
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace privauctiond {

inline constexpr size_t kMaxAuctionIdBytes = 64;
inline constexpr size_t kMaxTaskNameBytes = 256;

// nullopt when `id` is 1 to 64 bytes of [A-Za-z0-9._-]; else what is wrong with it (never the
// id itself: it may be anything a client sent).
inline std::optional<std::string> AuctionIdProblem(std::string_view id) {
  if (id.empty() || id.size() > kMaxAuctionIdBytes) {
    return "an auction id must have 1 to " + std::to_string(kMaxAuctionIdBytes) + " characters";
  }
  for (const char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) return std::string("an auction id may contain only A-Z, a-z, 0-9, '.', '_' and '-'");
  }
  return std::nullopt;
}

// nullopt when `name` is 1 to 256 bytes without control characters (bytes below 0x20, and
// 0x7f; UTF-8 is welcome); else what is wrong with it, to follow "task name K of M ".
inline std::optional<std::string> TaskNameProblem(std::string_view name) {
  bool printable = true;
  for (const char c : name) {
    printable = printable && static_cast<unsigned char>(c) >= 0x20 && c != 0x7f;
  }
  if (name.empty() || name.size() > kMaxTaskNameBytes || !printable) {
    return "must be 1 to " + std::to_string(kMaxTaskNameBytes) +
           " bytes without control characters";
  }
  return std::nullopt;
}

}  // namespace privauctiond
