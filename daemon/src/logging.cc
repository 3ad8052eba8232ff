// The daemon's logger (logging.h).
#include "privauctiond/logging.h"

#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <vector>

#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <sys/stat.h>
#include <syslog.h>
// Without this, sd-journal.h's sd_journal_sendv macro stamps every entry with CODE_FILE= and
// CODE_LINE= of the sink's own call below; the caller's location, when spdlog has it, is sent
// instead (JournalSink).
#define SD_JOURNAL_SUPPRESS_LOCATION
#include <systemd/sd-journal.h>

namespace privauctiond {

using privauction::Result;
using privauction::Status;

std::string FieldPrefix(const LogFields& f) {
  std::string out;
  const auto add = [&out](std::string_view key, std::string_view value) {
    out += out.empty() ? "[" : " ";
    out.append(key).append("=").append(value);
  };
  if (!f.auction.empty()) add("auction", f.auction);
  if (!f.peer.empty()) add("peer", f.peer);
  if (f.round.has_value()) add("round", std::to_string(*f.round));
  if (!out.empty()) out += "] ";
  return out;
}

ParsedFields ParseFieldPrefix(std::string_view message) {
  ParsedFields fields;
  if (message.empty() || message.front() != '[') return fields;
  const size_t end = message.find("] ");
  if (end == std::string_view::npos) return fields;
  ParsedFields parsed;
  std::string_view rest = message.substr(1, end - 1);
  while (!rest.empty()) {
    const size_t space = rest.find(' ');
    const std::string_view token = rest.substr(0, space);
    rest = space == std::string_view::npos ? std::string_view() : rest.substr(space + 1);
    const size_t eq = token.find('=');
    if (eq == std::string_view::npos || eq + 1 == token.size()) return fields;
    const std::string_view key = token.substr(0, eq), value = token.substr(eq + 1);
    if (key == "auction") {
      parsed.auction = value;
    } else if (key == "peer") {
      parsed.peer = value;
    } else if (key == "round") {
      parsed.round = value;
    } else {
      return fields;  // not our prefix: no fields at all
    }
  }
  return parsed;
}

namespace {

// "KEY ID: ..." at the start of `line` gives ID; "" otherwise.
std::string_view LeadingSubject(std::string_view line, std::string_view key) {
  if (line.size() <= key.size() + 3 || line.substr(0, key.size()) != key ||
      line[key.size()] != ' ') {
    return {};
  }
  const std::string_view rest = line.substr(key.size() + 1);
  const size_t colon = rest.find(": ");
  if (colon == 0 || colon == std::string_view::npos) return {};
  const std::string_view id = rest.substr(0, colon);
  if (id.find_first_of(" =[]") != std::string_view::npos) return {};
  return id;
}

}  // namespace

ParsedFields ParseLineFields(std::string_view message) {
  ParsedFields fields = ParseFieldPrefix(message);
  std::string_view line = message;
  if (const size_t end = line.find("] "); !line.empty() && line.front() == '[' &&
                                          end != std::string_view::npos) {
    line = line.substr(end + 2);
  }
  if (fields.auction.empty()) fields.auction = LeadingSubject(line, "auction");
  if (fields.peer.empty()) fields.peer = LeadingSubject(line, "peer");
  return fields;
}

bool FdIsJournalStream(const char* journal_stream, int fd) {
  if (journal_stream == nullptr) return false;
  unsigned long long dev = 0, ino = 0;  // NOLINT(runtime/int): the format's types
  char tail = 0;
  if (std::sscanf(journal_stream, "%llu:%llu%c", &dev, &ino, &tail) != 2) return false;
  struct stat st {};
  if (fstat(fd, &st) != 0) return false;
  return static_cast<unsigned long long>(st.st_dev) == dev &&
         static_cast<unsigned long long>(st.st_ino) == ino;
}

namespace {

int Priority(spdlog::level::level_enum level) {
  switch (level) {
    case spdlog::level::trace:
    case spdlog::level::debug: return LOG_DEBUG;
    case spdlog::level::info: return LOG_INFO;
    case spdlog::level::warn: return LOG_WARNING;
    case spdlog::level::err: return LOG_ERR;
    case spdlog::level::critical: return LOG_CRIT;
    default: return LOG_INFO;
  }
}

// One journal entry per line, via the native protocol (sd_journal_sendv): MESSAGE=,
// PRIORITY=, SYSLOG_IDENTIFIER= and the fields of the line's prefix.
class JournalSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  explicit JournalSink(JournalSend send) : send_(std::move(send)) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& msg) override {
    const std::string_view payload(msg.payload.data(), msg.payload.size());
    const ParsedFields fields = ParseLineFields(payload);
    std::vector<std::string> items;
    items.reserve(6);
    items.push_back("MESSAGE=" + std::string(payload));
    items.push_back("PRIORITY=" + std::to_string(Priority(msg.level)));
    items.push_back("SYSLOG_IDENTIFIER=privauctiond");
    if (!fields.auction.empty()) items.push_back("AUCTION_ID=" + fields.auction);
    if (!fields.peer.empty()) items.push_back("PEER_ID=" + fields.peer);
    if (!fields.round.empty()) items.push_back("ROUND=" + fields.round);
    if (!msg.source.empty()) {  // the SPDLOG_LOGGER_* macros pass it; plain calls have none
      items.push_back(std::string("CODE_FILE=") + msg.source.filename);
      items.push_back("CODE_LINE=" + std::to_string(msg.source.line));
      if (msg.source.funcname != nullptr) {
        items.push_back(std::string("CODE_FUNC=") + msg.source.funcname);
      }
    }
    std::vector<struct iovec> iov;
    iov.reserve(items.size());
    for (std::string& item : items) iov.push_back({item.data(), item.size()});
    send_(iov.data(), static_cast<int>(iov.size()));
  }
  void flush_() override {}

 private:
  JournalSend send_;
};

}  // namespace

Result<spdlog::level::level_enum> ParseLogLevel(std::string_view name) {
  if (name == "trace") return spdlog::level::trace;
  if (name == "debug") return spdlog::level::debug;
  if (name == "info") return spdlog::level::info;
  if (name == "warn") return spdlog::level::warn;
  if (name == "error") return spdlog::level::err;
  return Status::InvalidArgument("log level must be trace, debug, info, warn or error, got \"" +
                                 std::string(name) + "\"");
}

Status SetLogLevel(spdlog::logger& log, std::string_view name) {
  PA_ASSIGN_OR_RETURN(const spdlog::level::level_enum level, ParseLogLevel(name));
  log.set_level(level);
  return Status::Ok();
}

Result<std::shared_ptr<spdlog::logger>> MakeLogger(const LoggerOptions& options) {
  PA_ASSIGN_OR_RETURN(const spdlog::level::level_enum level, ParseLogLevel(options.level));
  const bool journal =
      options.journal.value_or(FdIsJournalStream(std::getenv("JOURNAL_STREAM"), 2));
  try {
    spdlog::sink_ptr sink;
    if (journal) {
      JournalSend send = options.journal_send;
      if (!send) send = [](const struct iovec* iov, int n) { return sd_journal_sendv(iov, n); };
      sink = std::make_shared<JournalSink>(std::move(send));
      sink->set_pattern("%v");
    } else {
      sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
      sink->set_pattern("%Y-%m-%d %H:%M:%S.%e %-5l %v");
    }
    auto log = std::make_shared<spdlog::logger>(options.name, std::move(sink));
    log->set_level(level);
    log->flush_on(spdlog::level::info);
    return log;
  } catch (const std::exception& e) {
    return Status::Internal(std::string("cannot set up logging: ") + e.what());
  }
}

}  // namespace privauctiond
