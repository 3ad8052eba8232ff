#include "privauctiond/control_message.h"

#include "privauctiond/auction_names.h"

#include <type_traits>

#include "privauction/wire.h"
#include "privauctiond/net/session_setup.h"

namespace privauctiond {

std::string ValueBitsText(int value_bits) {
  return value_bits == kDerivedValueBits ? "derived" : std::to_string(value_bits);
}

using privauction::Bytes;
using privauction::Result;
using privauction::Status;

namespace {

enum : uint8_t { kReadyKind = 1, kStartKind = 2, kDeclineKind = 3 };

void PutU16(Bytes& out, uint16_t v) {
  out.push_back(static_cast<uint8_t>(v));
  out.push_back(static_cast<uint8_t>(v >> 8));
}

void PutId(Bytes& out, const std::string& id) {
  out.push_back(static_cast<uint8_t>(id.size()));
  out.insert(out.end(), id.begin(), id.end());
}

void PutHash(Bytes& out, const std::string& hash) {
  std::string h = hash;
  h.resize(kTaskHashChars, '0');
  out.insert(out.end(), h.begin(), h.end());
}

// Reads fields in order; the first failure sticks and names the field.
class Reader {
 public:
  explicit Reader(const Bytes& b) : b_(b) {}
  bool Need(size_t n, const char* field) {
    if (!error_.empty()) return false;
    if (b_.size() - pos_ < n) {
      error_ = std::string("truncated at ") + field;
      return false;
    }
    return true;
  }
  uint8_t U8(const char* field) { return Need(1, field) ? b_[pos_++] : 0; }
  uint16_t U16(const char* field) {
    if (!Need(2, field)) return 0;
    const uint16_t v = static_cast<uint16_t>(b_[pos_] | (b_[pos_ + 1] << 8));
    pos_ += 2;
    return v;
  }
  uint64_t U64(const char* field) {
    if (!Need(8, field)) return 0;
    const uint64_t v = privauction::GetU64(b_.data() + pos_);
    pos_ += 8;
    return v;
  }
  std::string Id(const char* field) {
    const size_t n = U8(field);
    if (!Need(n, field)) return {};
    std::string id(b_.begin() + static_cast<std::ptrdiff_t>(pos_),
                   b_.begin() + static_cast<std::ptrdiff_t>(pos_ + n));
    pos_ += n;
    if (!IsValidFleetAuctionId(id)) Fail(std::string(field) + " is not a valid auction id");
    return id;
  }
  std::string Hash(const char* field) {
    if (!Need(kTaskHashChars, field)) return {};
    std::string h(b_.begin() + static_cast<std::ptrdiff_t>(pos_),
                  b_.begin() + static_cast<std::ptrdiff_t>(pos_ + kTaskHashChars));
    pos_ += kTaskHashChars;
    for (char c : h) {
      if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) {
        Fail(std::string(field) + " is not lowercase hex");
        break;
      }
    }
    return h;
  }
  int Tasks(const char* field) {
    const int t = U16(field);
    if (error_.empty() && t < 1) Fail(std::string(field) + " is 0");
    return t;
  }
  int ValueBits(const char* field) {
    const int b = U8(field);
    if (error_.empty() && b != kDerivedValueBits && (b < kMinValueBits || b > kMaxValueBits)) {
      Fail(std::string(field) + " is outside " + std::to_string(kMinValueBits) + ".." +
           std::to_string(kMaxValueBits) + " and not 0 (derived)");
    }
    return b;
  }
  int Attempt(const char* field) {
    const int a = U8(field);
    if (error_.empty() && a >= kMaxAttempts) {
      Fail(std::string(field) + " is " + std::to_string(a) + ", above " +
           std::to_string(kMaxAttempts - 1));
    }
    return a;
  }
  void Fail(std::string why) {
    if (error_.empty()) error_ = std::move(why);
  }
  Status Done() {
    if (error_.empty() && pos_ != b_.size()) error_ = "trailing bytes";
    return error_.empty() ? Status::Ok() : Status::DataLoss("control message: " + error_);
  }

 private:
  const Bytes& b_;
  size_t pos_ = 0;
  std::string error_;
};

}  // namespace

bool IsValidFleetAuctionId(const std::string& id) { return !AuctionIdProblem(id).has_value(); }

std::string CanonicalTaskList(int tasks, const std::vector<std::string>& names) {
  std::string out = "tasks " + std::to_string(tasks) + "\n";
  for (const auto& n : names) out += std::to_string(n.size()) + ":" + n + "\n";
  return out;
}

std::string FleetTaskListHash(int tasks, const std::vector<std::string>& names) {
  return net::TaskListHash(CanonicalTaskList(tasks, names));
}

Bytes EncodeControl(const ControlMessage& message) {
  Bytes out;
  std::visit(
      [&](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, ReadyMessage>) {
          out.push_back(kReadyKind);
          PutU16(out, static_cast<uint16_t>(m.entries.size()));
          for (const auto& e : m.entries) {
            PutId(out, e.auction);
            PutU16(out, static_cast<uint16_t>(e.tasks));
            out.push_back(static_cast<uint8_t>(e.value_bits));
            PutHash(out, e.task_hash);
            out.push_back(static_cast<uint8_t>(e.attempt));
          }
        } else if constexpr (std::is_same_v<T, StartMessage>) {
          out.push_back(kStartKind);
          PutId(out, m.auction);
          privauction::PutU64(out, m.session);
          PutU16(out, static_cast<uint16_t>(m.tasks));
          out.push_back(static_cast<uint8_t>(m.value_bits));
          PutHash(out, m.task_hash);
          out.push_back(static_cast<uint8_t>(m.attempt));
          privauction::PutU64(out, m.participants);
        } else {
          out.push_back(kDeclineKind);
          PutId(out, m.auction);
          privauction::PutU64(out, m.session);
        }
      },
      message);
  return out;
}

Result<ControlMessage> DecodeControl(const Bytes& payload) {
  Reader r(payload);
  const uint8_t kind = r.U8("kind");
  ControlMessage out;
  switch (kind) {
    case kReadyKind: {
      ReadyMessage m;
      const size_t n = r.U16("count");
      if (n > kMaxReadyEntries) r.Fail("more than " + std::to_string(kMaxReadyEntries) + " entries");
      for (size_t i = 0; i < n && r.Need(1, "entry"); ++i) {
        ReadyEntry e;
        e.auction = r.Id("auction");
        e.tasks = r.Tasks("tasks");
        e.value_bits = r.ValueBits("value bits");
        e.task_hash = r.Hash("task hash");
        e.attempt = r.Attempt("attempt");
        m.entries.push_back(std::move(e));
      }
      out = std::move(m);
      break;
    }
    case kStartKind: {
      StartMessage m;
      m.auction = r.Id("auction");
      m.session = r.U64("session");
      m.tasks = r.Tasks("tasks");
      m.value_bits = r.ValueBits("value bits");
      m.task_hash = r.Hash("task hash");
      m.attempt = r.Attempt("attempt");
      m.participants = r.U64("participants");
      if (m.session == 0) r.Fail("session is 0");
      if (m.participants == 0) r.Fail("participants is empty");
      out = std::move(m);
      break;
    }
    case kDeclineKind: {
      DeclineMessage m;
      m.auction = r.Id("auction");
      m.session = r.U64("session");
      out = std::move(m);
      break;
    }
    default:
      if (payload.empty()) break;  // Reader already failed on "kind"
      r.Fail("unknown kind " + std::to_string(kind));
  }
  PA_RETURN_IF_ERROR(r.Done());
  return out;
}

}  // namespace privauctiond
