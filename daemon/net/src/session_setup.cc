#include "privauctiond/net/session_setup.h"

#include <algorithm>

#include <cstdio>

#include <openssl/evp.h>

#include "privauctiond/net/frame_codec.h"
#include "privauctiond/net/tls_identity.h"

namespace privauctiond::net {

using privauction::Bytes;
using privauction::Clock;
using privauction::Result;
using privauction::Status;

namespace {

constexpr const char* kMagic = "privauction-setup 1";
constexpr size_t kMaxProposalBytes = 64 * 1024;

// The proposal as an ordered list of (field, value), the order fields are compared in.
std::vector<std::pair<std::string, std::string>> Fields(const SessionProposal& p) {
  std::vector<std::pair<std::string, std::string>> out;
  out.emplace_back("session", std::to_string(p.session_id));
  std::string parties;
  for (size_t i = 0; i < p.parties.size(); ++i) parties += (i == 0 ? "" : ",") + p.parties[i];
  out.emplace_back("parties", parties);
  for (const auto& kv : p.params) out.emplace_back("param." + kv.first, kv.second);
  out.emplace_back("tasks", p.task_hash);
  return out;
}

bool CleanText(const std::string& s, bool allow_equals) {
  for (const char c : s) {
    if (c < 0x20 || c > 0x7e || (!allow_equals && c == '=')) return false;
  }
  return true;
}

// The first parameter with a reserved name ("test..."), or empty.
std::string ReservedParam(const SessionProposal& p) {
  for (const auto& kv : p.params) {
    if (kv.first.rfind("test", 0) == 0) return kv.first;
  }
  return "";
}

}  // namespace

Status RefuseTestHooks(const privauction::AuctionParams& params) {
  const auto& h = params.test_hooks;
  const char* hook = h.reveal_perturbation ? "reveal_perturbation"
                     : h.noise_sink        ? "noise_sink"
                     : h.allow_small_kappa ? "allow_small_kappa"
                                           : nullptr;
  if (hook == nullptr) return Status::Ok();
  return Status::InvalidArgument(std::string("session set-up: test hook ") + hook +
                                 " is set; test hooks never run in a session between peers");
}

Bytes EncodeProposal(const SessionProposal& p) {
  std::string text = std::string(kMagic) + "\n";
  for (const auto& [k, v] : Fields(p)) text += k + "=" + v + "\n";
  return Bytes(text.begin(), text.end());
}

Result<SessionProposal> DecodeProposal(const Bytes& bytes) {
  if (bytes.size() > kMaxProposalBytes) return Status::DataLoss("set-up proposal too large");
  const std::string text(bytes.begin(), bytes.end());
  size_t pos = text.find('\n');
  if (pos == std::string::npos || text.substr(0, pos) != kMagic) {
    return Status::DataLoss("set-up proposal: unknown version");
  }
  SessionProposal p;
  bool have_session = false, have_parties = false, have_tasks = false;
  size_t start = pos + 1;
  while (start < text.size()) {
    const size_t end = text.find('\n', start);
    if (end == std::string::npos) return Status::DataLoss("set-up proposal: unterminated line");
    const std::string line = text.substr(start, end - start);
    start = end + 1;
    const size_t eq = line.find('=');
    if (eq == std::string::npos || eq == 0) return Status::DataLoss("set-up proposal: bad line");
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    if (!CleanText(key, false) || !CleanText(value, true)) {
      return Status::DataLoss("set-up proposal: non-printable text");
    }
    if (have_tasks) return Status::DataLoss("set-up proposal: field after 'tasks'");
    if (key == "session") {
      if (have_session || value.empty() || value.size() > 20 ||
          value.find_first_not_of("0123456789") != std::string::npos) {
        return Status::DataLoss("set-up proposal: bad session id");
      }
      // At most 20 digits, and not above 2^64 - 1 (compared as text: no conversion can throw).
      if (value.size() == 20 && value > "18446744073709551615") {
        return Status::DataLoss("set-up proposal: bad session id");
      }
      p.session_id = 0;
      for (const char c : value) p.session_id = p.session_id * 10 + static_cast<uint64_t>(c - '0');
      if (std::to_string(p.session_id) != value) {  // leading zeros
        return Status::DataLoss("set-up proposal: bad session id");
      }
      have_session = true;
    } else if (key == "parties") {
      if (!have_session || have_parties) return Status::DataLoss("set-up proposal: field order");
      size_t s = 0;
      while (s <= value.size()) {
        const size_t c = value.find(',', s);
        const size_t e = c == std::string::npos ? value.size() : c;
        p.parties.push_back(value.substr(s, e - s));
        if (!ValidatePeerId(p.parties.back()).ok()) {
          return Status::DataLoss("set-up proposal: bad party id");
        }
        if (c == std::string::npos) break;
        s = c + 1;
      }
      have_parties = true;
    } else if (key.rfind("param.", 0) == 0) {
      if (!have_parties) return Status::DataLoss("set-up proposal: field order");
      p.params.emplace_back(key.substr(6), value);
    } else if (key == "tasks") {
      if (!have_parties) return Status::DataLoss("set-up proposal: field order");
      p.task_hash = value;
      have_tasks = true;
    } else {
      return Status::DataLoss("set-up proposal: unknown field");
    }
  }
  if (!have_tasks) return Status::DataLoss("set-up proposal: missing fields");
  return p;
}

FieldDifference FirstDifference(const SessionProposal& ours, const SessionProposal& theirs) {
  const auto a = Fields(ours), b = Fields(theirs);
  for (size_t i = 0; i < a.size() || i < b.size(); ++i) {
    if (i >= a.size()) return {b[i].first, "(none)", b[i].second};
    if (i >= b.size()) return {a[i].first, a[i].second, "(none)"};
    if (a[i].first != b[i].first) return {a[i].first, a[i].second, "(field " + b[i].first + ")"};
    if (a[i].second != b[i].second) return {a[i].first, a[i].second, b[i].second};
  }
  return {};
}

std::string TaskListHash(const std::string& canonical) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_Digest(canonical.data(), canonical.size(), digest, &len, EVP_sha256(), nullptr);
  std::string hex;
  char buf[3];
  for (unsigned i = 0; i < len; ++i) {
    std::snprintf(buf, sizeof(buf), "%02x", digest[i]);
    hex += buf;
  }
  return hex;
}

Status AgreeOnSession(privauction::Transport& transport, const SessionProposal& mine,
                      Clock::time_point deadline, const std::vector<int>& with, int* culprit) {
  const int n = transport.parties();
  auto blame = [&](int p) {
    if (culprit != nullptr) *culprit = p;
  };
  auto skip = [&](int p) {
    return p == transport.self() ||
           (!with.empty() && std::find(with.begin(), with.end(), p) == with.end());
  };
  if (static_cast<int>(mine.parties.size()) != n) {
    return Status::InvalidArgument("session set-up: the party list has " +
                                   std::to_string(mine.parties.size()) + " entries for " +
                                   std::to_string(n) + " parties");
  }
  if (const std::string reserved = ReservedParam(mine); !reserved.empty()) {
    return Status::InvalidArgument("session set-up: parameter '" + reserved +
                                   "' is reserved for test hooks, which never run in a session");
  }
  // Sent to every other party even when one send fails (a dead peer), so the others get our
  // proposal, find the dead peer themselves and fail at once, instead of waiting for us until
  // the set-up deadline.
  const Bytes encoded = EncodeProposal(mine);
  Status unreachable = Status::Ok();
  for (int p = 0; p < n; ++p) {
    if (skip(p)) continue;
    Status s = transport.Send(p, 0, kSetupStep, encoded);
    if (!s.ok() && unreachable.ok()) {
      blame(p);
      unreachable = Status::Unavailable("session set-up: cannot reach party " +
                                        std::to_string(p) + " (" + mine.parties[p] +
                                        "): " + s.message());
    }
  }
  if (!unreachable.ok()) return unreachable;
  for (int p = 0; p < n; ++p) {
    if (skip(p)) continue;
    const std::string who = "party " + std::to_string(p) + " (" + mine.parties[p] + ")";
    Result<Bytes> r = transport.Receive(p, 0, kSetupStep, deadline);
    blame(p);  // undone below when its proposal is fine
    if (!r.ok()) {
      return Status(r.status().code(),
                    "session set-up: no proposal from " + who + ": " + r.status().message());
    }
    Result<SessionProposal> theirs = DecodeProposal(*r);
    if (!theirs.ok()) {
      return Status::DataLoss("session set-up: malformed proposal from " + who + ": " +
                              theirs.status().message());
    }
    if (const std::string reserved = ReservedParam(*theirs); !reserved.empty()) {
      return Status::FailedPrecondition("session set-up: " + who + " proposes parameter '" +
                                        reserved + "', reserved for test hooks");
    }
    const FieldDifference d = FirstDifference(mine, *theirs);
    if (!d.field.empty()) {
      return Status::FailedPrecondition("session set-up: " + who + " differs on field '" +
                                        d.field + "' (ours: " + d.ours + ", theirs: " + d.theirs +
                                        ")");
    }
    blame(-1);
  }
  return Status::Ok();
}

}  // namespace privauctiond::net
