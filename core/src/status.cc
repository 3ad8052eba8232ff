#include "privauction/status.h"

#include "privauction/wire.h"

namespace privauction {

const char* StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk: return "OK";
    case StatusCode::kInvalidArgument: return "INVALID_ARGUMENT";
    case StatusCode::kOutOfRange: return "OUT_OF_RANGE";
    case StatusCode::kFailedPrecondition: return "FAILED_PRECONDITION";
    case StatusCode::kAborted: return "ABORTED";
    case StatusCode::kDeadlineExceeded: return "DEADLINE_EXCEEDED";
    case StatusCode::kDataLoss: return "DATA_LOSS";
    case StatusCode::kInternal: return "INTERNAL";
    case StatusCode::kUnavailable: return "UNAVAILABLE";
    case StatusCode::kResourceExhausted: return "RESOURCE_EXHAUSTED";
    case StatusCode::kIntegrity: return "INTEGRITY";
  }
  return "UNKNOWN";
}

namespace {
const char* CauseText(StatusCode cause) {
  switch (cause) {
    case StatusCode::kDeadlineExceeded: return "timeout";
    case StatusCode::kDataLoss: return "malformed frame";
    case StatusCode::kUnavailable: return "link lost";
    case StatusCode::kIntegrity: return "integrity check failed";
    default: return StatusCodeName(cause);
  }
}
}  // namespace

Status Status::Aborted(const AbortInfo& info, std::string_view where) {
  std::string m = "session " + std::to_string(info.session) + " aborted at " +
                  StepText(info.step) + ": " + CauseText(info.cause);
  if (!where.empty()) m += " at " + std::string(where);
  if (info.culprit >= 0) m += " from party " + std::to_string(info.culprit);
  if (info.reporter >= 0 && info.reporter != info.culprit) {
    m += " (reported by party " + std::to_string(info.reporter) + ")";
  }
  Status s(StatusCode::kAborted, std::move(m));
  s.abort_ = info;
  return s;
}

std::string Status::ToString() const {
  if (ok()) return "OK";
  return std::string(StatusCodeName(code_)) + ": " + message_;
}

}  // namespace privauction
