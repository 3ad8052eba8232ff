// Status and Result<T>: errors as values across the core.
//
// The MPC core never throws across its API. A peer timing out, a malformed frame or a bad
// parameter are expected outcomes and come back as a Status; an abort that every party must
// agree on carries the step and the party that caused it. Messages never contain secret values
// (valuations, shares, keys, prices): only ids, sizes, indices and steps.
#pragma once

#include <cassert>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace privauction {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  // bad parameter or input, detected before anything is shared
  kOutOfRange,       // value outside its declared range
  kFailedPrecondition,
  kAborted,          // an MPC session ended with an agreed abort
  kDeadlineExceeded,
  kDataLoss,         // malformed frame or inconsistent shares
  kInternal,
  kUnavailable,
  kResourceExhausted,  // e.g. an iteration cap was reached
  kIntegrity,          // malicious security: a party was caught deviating from the protocol
};

const char* StatusCodeName(StatusCode code);

// Details of an agreed abort: which step of which session, which party is blamed (-1: none),
// why, and which party observed it (the reporter: -1 unknown). Every party of a session reports
// the same AbortInfo. A culprit other than the reporter is the reporter's claim, not a fact:
// any party can send an abort naming anyone (doc/threat-model.md, "Hostile peers").
struct AbortInfo {
  uint64_t session = 0;
  uint64_t step = 0;
  int culprit = -1;
  StatusCode cause = StatusCode::kAborted;  // kDeadlineExceeded, kDataLoss, ...
  int reporter = -1;
  friend bool operator==(const AbortInfo&, const AbortInfo&) = default;
};

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }
  static Status InvalidArgument(std::string m) { return {StatusCode::kInvalidArgument, std::move(m)}; }
  static Status OutOfRange(std::string m) { return {StatusCode::kOutOfRange, std::move(m)}; }
  static Status FailedPrecondition(std::string m) {
    return {StatusCode::kFailedPrecondition, std::move(m)};
  }
  static Status DeadlineExceeded(std::string m) {
    return {StatusCode::kDeadlineExceeded, std::move(m)};
  }
  static Status DataLoss(std::string m) { return {StatusCode::kDataLoss, std::move(m)}; }
  static Status Internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }
  static Status Unavailable(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }
  static Status ResourceExhausted(std::string m) {
    return {StatusCode::kResourceExhausted, std::move(m)};
  }
  static Status Integrity(std::string m) { return {StatusCode::kIntegrity, std::move(m)}; }
  // The agreed abort of a session; the message is derived from `info` so that every party's
  // text is identical. `where`, if given, follows the cause ("integrity check failed at
  // <where>"): the protocol phase of the abort's step, the same on every party at that step.
  static Status Aborted(const AbortInfo& info, std::string_view where = {});

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  const std::optional<AbortInfo>& abort_info() const { return abort_; }
  std::string ToString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
  std::optional<AbortInfo> abort_;
};

// A value or an error. Small on purpose (std::expected is C++23).
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : v_(std::move(status)) { assert(!std::get<Status>(v_).ok()); }  // NOLINT

  bool ok() const { return std::holds_alternative<T>(v_); }
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(v_);
  }
  T& value() & { assert(ok()); return std::get<T>(v_); }
  const T& value() const& { assert(ok()); return std::get<T>(v_); }
  T&& value() && { assert(ok()); return std::get<T>(std::move(v_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace privauction

// Return early on error. Usable with Status or Result<T> expressions.
#define PA_CONCAT_INNER(a, b) a##b
#define PA_CONCAT(a, b) PA_CONCAT_INNER(a, b)
#define PA_RETURN_IF_ERROR(expr)                              \
  do {                                                        \
    const ::privauction::Status pa_status_ = (expr);          \
    if (!pa_status_.ok()) return pa_status_;                  \
  } while (0)
#define PA_ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                             \
  if (!tmp.ok()) return tmp.status();            \
  lhs = std::move(tmp).value()
#define PA_ASSIGN_OR_RETURN(lhs, expr) \
  PA_ASSIGN_OR_RETURN_IMPL(PA_CONCAT(pa_result_, __LINE__), lhs, expr)
