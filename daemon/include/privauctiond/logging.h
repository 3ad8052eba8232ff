// The daemon's logger: spdlog, to the systemd journal with structured fields when stderr is the
// journal, else to stderr.
//
// Journal detection (systemd.exec(5)): systemd sets JOURNAL_STREAM=<device>:<inode> when it
// connects stdout/stderr to the journal; stderr is the journal only if fstat(2) of fd 2 gives
// that pair (a child whose stderr was redirected inherits the variable but not the stream).
// spdlog's own systemd sink is not used: it drops lines silently when no journald listens.
//
// Fields: a line may carry an auction id, a peer id and a round (LogFields). They are written
// as a prefix "[auction=a7 peer=robot-02 round=12] " that reads well on stderr, and the journal
// sink turns the prefix into AUCTION_ID=, PEER_ID= and ROUND= besides MESSAGE=, PRIORITY= and
// SYSLOG_IDENTIFIER=privauctiond. Auction and peer ids cannot contain ' ', '=' or ']'
// (ValidateAuctionId, ValidatePeerId), so the prefix is unambiguous.
//
// Secrets: nothing here filters; callers log only ids, sizes, counts and durations, never a
// value, share, key, price or another robot's assignment.
//
// Threading: the loggers are spdlog's _mt kind: any thread may log and SetLogLevel at any time.
// Errors: MakeLogger and SetLogLevel never throw.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <spdlog/logger.h>
#include <sys/uio.h>

#include "privauction/status.h"

namespace privauctiond {

struct LogFields {
  std::string_view auction;  // empty: none
  std::string_view peer;
  std::optional<uint64_t> round;

  static LogFields Auction(std::string_view id) {
    LogFields f;
    f.auction = id;
    return f;
  }
  static LogFields Peer(std::string_view id) {
    LogFields f;
    f.peer = id;
    return f;
  }
};

// "[auction=A peer=P round=R] " for the fields present; "" when none is.
std::string FieldPrefix(const LogFields& fields);

// Logs `fmt` with `fields` in front. Cheap when `level` is off.
template <typename... Args>
void LogWith(spdlog::logger& log, spdlog::level::level_enum level, const LogFields& fields,
             fmt::format_string<Args...> fmt, Args&&... args) {
  if (!log.should_log(level)) return;
  log.log(level, "{}{}", FieldPrefix(fields), fmt::format(fmt, std::forward<Args>(args)...));
}

// The fields of a prefixed line; `message` is left as it is (the journal shows the whole line).
struct ParsedFields {
  std::string auction, peer, round;
};
ParsedFields ParseFieldPrefix(std::string_view message);
// What the journal sink attaches to a line: the prefix's fields, and where a field is not in
// the prefix, the line's subject: most lines name it first, "auction a7: started ..." or
// "peer robot-02: link up ...", and so carry AUCTION_ID=a7 or PEER_ID=robot-02 as well. The
// subject is taken only when it is one token (no ' ', '=', '[' or ']') followed by ": ".
ParsedFields ParseLineFields(std::string_view message);

// True when `journal_stream` (the value of JOURNAL_STREAM, may be null) names the device and
// inode of `fd`.
bool FdIsJournalStream(const char* journal_stream, int fd);

// The journal's native protocol entry point; sd_journal_sendv by default, replaceable in tests.
using JournalSend = std::function<int(const struct iovec* iov, int n)>;

struct LoggerOptions {
  std::string name = "privauctiond";
  std::string level = "info";  // trace | debug | info | warn | error
  // nullopt: decide by FdIsJournalStream(getenv("JOURNAL_STREAM"), 2).
  std::optional<bool> journal;
  JournalSend journal_send;  // empty: sd_journal_sendv
};

// A new logger (not registered with spdlog's global registry). On the journal lines carry no
// timestamp of their own; on stderr they read "2024-05-01 12:00:00.123 info  message".
privauction::Result<std::shared_ptr<spdlog::logger>> MakeLogger(const LoggerOptions& options);

// Parses trace | debug | info | warn | error.
privauction::Result<spdlog::level::level_enum> ParseLogLevel(std::string_view name);
// Changes `log`'s level (e.g. after SIGHUP); InvalidArgument for an unknown name.
privauction::Status SetLogLevel(spdlog::logger& log, std::string_view name);

}  // namespace privauctiond
