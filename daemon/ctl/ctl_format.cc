#include "ctl_format.h"

#include <cstdio>
#include <sstream>

namespace privauctiond::ctl {
namespace {

using nlohmann::json;
using privauction::Result;
using privauction::Status;

std::string Str(const json& obj, const char* key, const std::string& fallback = "") {
  const auto it = obj.find(key);
  return it != obj.end() && it->is_string() ? it->get<std::string>() : fallback;
}

// "robot-01, robot-02" of a list of strings.
std::string List(const json& list) {
  std::string out;
  if (!list.is_array()) return out;
  for (size_t i = 0; i < list.size(); ++i) {
    out += (i == 0 ? "" : ", ") + (list[i].is_string() ? list[i].get<std::string>() : "?");
  }
  return out;
}

bool NonEmptyList(const json& a, const char* key) {
  const auto it = a.find(key);
  return it != a.end() && it->is_array() && !it->empty();
}

// A few hundred bytes (a committee client's traffic) in bytes, the rest in MB.
std::string Amount(unsigned long long bytes) {
  char text[48];
  if (bytes > 0 && bytes < 100000) {
    std::snprintf(text, sizeof(text), "%llu bytes", bytes);
  } else {
    std::snprintf(text, sizeof(text), "%.1f MB", static_cast<double>(bytes) / 1e6);
  }
  return text;
}

unsigned long long Count(const json& obj, const char* key) {
  const auto it = obj.find(key);
  return it != obj.end() && it->is_number_unsigned() ? it->get<unsigned long long>()
         : it != obj.end() && it->is_number_integer() && it->get<int64_t>() > 0
             ? static_cast<unsigned long long>(it->get<int64_t>())
             : 0;
}

// "; 12.3 s, iteration 5 (at most 10000), step 420, 1.2 MB sent; per iteration 84 rounds,
// 0.3 MB" of a running auction's progress.
std::string ProgressText(const json& p) {
  if (!p.is_object()) return "";
  char head[64];
  const double elapsed = p.value("elapsed_s", json()).is_number() ? p["elapsed_s"].get<double>() : 0;
  std::snprintf(head, sizeof(head), "; %.1f s", elapsed);
  std::string out = head;
  if (Count(p, "iterations") > 0) {
    out += ", iteration " + std::to_string(Count(p, "iterations"));
    if (Count(p, "fixed_iterations") > 0) {
      out += " of " + std::to_string(Count(p, "fixed_iterations"));
    } else if (Count(p, "max_iterations") > 0) {
      out += " (at most " + std::to_string(Count(p, "max_iterations")) + ")";
    }
  }
  if (Count(p, "step") > 0) out += ", step " + std::to_string(Count(p, "step"));
  if (Count(p, "bytes_sent") > 0) out += ", " + Amount(Count(p, "bytes_sent")) + " sent";
  if (Count(p, "rounds_per_iteration") > 0) {
    out += "; per iteration " + std::to_string(Count(p, "rounds_per_iteration")) + " rounds, " +
           Amount(Count(p, "bytes_per_iteration"));
  }
  return out;
}

// "a7 (5 tasks, value_bits 9)" plus ", not ready: robot-03, robot-04" when someone is not ready,
// the absent robots, and for the running one whom it runs among and its attempt.
std::string AuctionLine(const json& a) {
  std::string line = Str(a, "id", "?");
  if (const auto tasks = a.find("tasks"); tasks != a.end() && tasks->is_number_integer()) {
    line += " (" + std::to_string(tasks->get<int64_t>()) + " tasks";
    if (const auto bits = a.find("value_bits"); bits != a.end() && bits->is_number_integer()) {
      line += ", value_bits " + std::to_string(bits->get<int64_t>());
    } else if (Str(a, "value_range") == "derived") {
      line += ", value_bits derived";
    }
    line += ")";
  }
  if (const auto nr = a.find("not_ready"); nr != a.end() && nr->is_array() && !nr->empty()) {
    line += ", not ready:";
    for (size_t i = 0; i < nr->size(); ++i) {
      line += (i == 0 ? " " : ", ") + ((*nr)[i].is_string() ? (*nr)[i].get<std::string>() : "?");
    }
  }
  if (NonEmptyList(a, "absent")) line += ", absent " + List(a["absent"]);
  if (NonEmptyList(a, "participants")) {
    line += ", among " + List(a["participants"]);
    if (a.value("threshold", json()).is_number_integer()) {
      line += " (t = " + std::to_string(a["threshold"].get<int64_t>()) + ")";
    }
  }
  if (a.value("attempt", json()).is_number_integer() && a["attempt"].get<int64_t>() > 1) {
    line += ", attempt " + std::to_string(a["attempt"].get<int64_t>());
  }
  if (Str(a, "stage", "") == "setup") line += ", setting up";
  if (const auto p = a.find("progress"); p != a.end()) line += ProgressText(*p);
  if (const auto w = a.find("waiting_for"); w != a.end() && w->is_object()) {
    line += "; " + Str(*w, "text", "waiting");
  }
  return line;
}


std::string LastAuctionLine(const json& last) {
  std::ostringstream out;
  out << Str(last, "id", "?") << " " << Str(last, "state", "?");
  if (last.value("iterations", json()).is_number()) {
    char figures[160];
    std::snprintf(figures, sizeof(figures), ": %lld iterations, %llu rounds, %s sent, %.0f ms",
                  static_cast<long long>(last.value("iterations", 0LL)),
                  static_cast<unsigned long long>(last.value("rounds", 0ULL)),
                  Amount(last.value("bytes_sent", 0ULL)).c_str(), last.value("duration_ms", 0.0));
    out << figures;
    if (const auto bits = last.find("value_bits"); bits != last.end() && bits->is_number_integer()) {
      out << ", value_bits " << bits->get<int64_t>();
    }
    // The PRF output this daemon drew (doc/protocols.md, "The PRF"): its CPU on a robot without
    // AES instructions.
    if (const auto prf = last.value("prf_bytes", 0ULL); prf > 0) {
      out << ", " << Amount(prf) << " of PRF output";
    }
  }
  if (NonEmptyList(last, "participants")) {
    out << ", among " << last["participants"].size() << " peers";
    if (last.value("threshold", json()).is_number_integer()) {
      out << " (t = " << last["threshold"].get<int64_t>() << ")";
    }
  }
  if (last.value("attempts", json()).is_number_integer() && last["attempts"].get<int64_t>() > 1) {
    out << ", " << last["attempts"].get<int64_t>() << " attempts";
  }
  if (const std::string reason = Str(last, "reason"); !reason.empty()) out << " (" << reason << ")";
  return out.str();
}

void PrintPeers(const json& peers, std::ostringstream& out) {
  size_t up = 0, linked = 0;
  for (const json& p : peers) {
    up += Str(p, "link") == "up" ? 1 : 0;
    linked += Str(p, "link") != "none" ? 1 : 0;
  }
  out << "peers: " << up << " of " << linked << " linked";
  if (linked < peers.size()) out << " (committee client: no link to the other clients)";
  out << "\n";
  for (const json& p : peers) {
    char line[256];
    std::snprintf(line, sizeof(line), "  %-24s %-7s %s", Str(p, "id", "?").c_str(),
                  Str(p, "role", "?").c_str(), Str(p, "link", "?").c_str());
    out << line;
    if (p.contains("committee") && p["committee"].is_boolean() && p["committee"].get<bool>()) {
      out << " (committee)";
    }
    if (const std::string err = Str(p, "last_error"); !err.empty() && Str(p, "link") != "up") {
      out << " (" << err << ")";
    }
    out << "\n";
  }
}

void PrintAuctions(const char* label, const json& list, std::ostringstream& out) {
  if (!list.is_array() || list.empty()) {
    out << label << ": none\n";
    return;
  }
  out << label << ":\n";
  for (const json& a : list) out << "  " << AuctionLine(a) << "\n";
}

}  // namespace

Result<ResultView> ViewResult(const json& r) {
  const std::string auction = "auction " + Str(r, "auction", "?");
  const std::string state = Str(r, "state");
  const auto task = r.find("task");
  if (state == "assigned") {
    if (task == r.end() || !task->is_number_integer()) {
      return Status::DataLoss("the daemon said assigned but gave no task index");
    }
    std::string line = auction + ": assigned task " + std::to_string(task->get<int64_t>());
    if (const std::string name = Str(r, "task_name"); !name.empty()) line += " (" + name + ")";
    return ResultView{line, kExitOk};
  }
  if (state == "unassigned") {
    return ResultView{auction + ": no task (more robots than tasks)", kExitOk};
  }
  if (state == "pending") return ResultView{auction + ": pending", kExitPending};
  if (state == "aborted") {
    return ResultView{auction + ": aborted: " + Str(r, "reason", "no reason given"), kExitAborted};
  }
  if (state == "missed") {
    return ResultView{auction + ": missed: " + Str(r, "reason", "no reason given") +
                          "; submit again under a new id",
                      kExitMissed};
  }
  return Status::DataLoss("the daemon sent a result without a known state");
}

json ResultJson(const json& r) {
  json out = r;  // the socket's answer, "ok" included, like submit --json and status --json
  if (!out.contains("task") || !out["task"].is_number_integer()) out["task"] = nullptr;
  const std::string state = Str(r, "state");
  if ((state == "aborted" || state == "missed") && !out.contains("reason")) out["reason"] = "";
  return out;
}

Result<std::string> FormatStatus(const json& s) {
  try {
    std::ostringstream out;
    const json peer = s.value("peer", json::object());
    const std::string committee = Str(peer, "committee");
    out << Str(peer, "id", "?") << " (" << Str(peer, "role", "?")
        << (committee.empty() ? "" : ", committee " + committee) << "), privauctiond "
        << Str(s, "version", "?") << "\n";
    PrintPeers(s.value("peers", json::array()), out);
    if (const json q = s.value("quorum", json()); q.is_object()) {
      if (q.contains("members")) {
        out << "quorum: " << q.value("members", 0) << " of " << q.value("of_members", 0)
            << " committee members";
      } else {
        out << "quorum: " << q.value("robots", 0) << " of " << q.value("of", 0) << " robots";
      }
      out << "; gathering window " << q.value("gather_ms", 0) << " ms\n";
    }
    const json running = s.value("running", json());
    out << "running: " << (running.is_object() ? AuctionLine(running) : "none") << "\n";
    PrintAuctions("queued", s.value("queued", json::array()), out);
    PrintAuctions("waiting", s.value("waiting", json::array()), out);
    const json last = s.value("last_auction", json());
    out << "last auction: " << (last.is_object() ? LastAuctionLine(last) : "none") << "\n";
    return out.str();
  } catch (const json::exception&) {
    return Status::DataLoss("the daemon sent a status object of an unexpected shape");
  }
}

std::string FormatError(const json& r) {
  const json err = r.value("error", json::object());
  if (!err.is_object()) return "the daemon refused the request";
  return Str(err, "code", "error") + ": " + Str(err, "message", "no message");
}

Result<ResultView> ViewEvent(const json& e) {
  const std::string kind = Str(e, "event");
  const std::string auction = "auction " + Str(e, "auction", "?");
  if (kind == "result") return ViewResult(e);
  if (kind == "submitted") {
    return ResultView{auction + ": submitted (" + std::to_string(Count(e, "tasks")) + " tasks)",
                      kExitOk};
  }
  if (kind == "started") {
    std::string line = auction + ": started (attempt " + std::to_string(Count(e, "attempt"));
    if (NonEmptyList(e, "participants")) line += ", among " + List(e["participants"]);
    return ResultView{line + ")", kExitOk};
  }
  if (kind == "retried") {
    return ResultView{auction + ": attempt " + std::to_string(Count(e, "attempt")) +
                          " ended: " + Str(e, "reason", "?") + "; it runs again",
                      kExitOk};
  }
  return Status::DataLoss("the daemon sent an event of unknown kind \"" + kind + "\"");
}

}  // namespace privauctiond::ctl
