// The local API's wire format (api_protocol.h, doc/api.md). nlohmann-json is an adapter edge:
// parsing runs with exceptions off, and every access is type-checked first, so nothing throws.
#include "privauctiond/api_protocol.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "privauctiond/auction_names.h"
#include "privauctiond/control_message.h"  // kMinValueBits, kMaxValueBits

namespace privauctiond {

using Json = nlohmann::json;
using OrderedJson = nlohmann::ordered_json;  // responses keep the field order of doc/api.md

const char* ApiErrorName(ApiErrorCode code) {
  switch (code) {
    case ApiErrorCode::kBadRequest: return "bad_request";
    case ApiErrorCode::kTooLarge: return "too_large";
    case ApiErrorCode::kUnknownOp: return "unknown_op";
    case ApiErrorCode::kBadAuctionId: return "bad_auction_id";
    case ApiErrorCode::kWrongLength: return "wrong_length";
    case ApiErrorCode::kOutOfRange: return "out_of_range";
    case ApiErrorCode::kTaskListMismatch: return "task_list_mismatch";
    case ApiErrorCode::kValueBitsMismatch: return "value_bits_mismatch";
    case ApiErrorCode::kAlreadySubmitted: return "already_submitted";
    case ApiErrorCode::kAuctionRunning: return "auction_running";
    case ApiErrorCode::kAuctionFinished: return "auction_finished";
    case ApiErrorCode::kNotARobot: return "not_a_robot";
    case ApiErrorCode::kUnknownAuction: return "unknown_auction";
    case ApiErrorCode::kBusy: return "busy";
    case ApiErrorCode::kShuttingDown: return "shutting_down";
    case ApiErrorCode::kTimeout: return "timeout";
    case ApiErrorCode::kUnsupportedApi: return "unsupported_api";
    case ApiErrorCode::kAuctionMissed: return "auction_missed";
  }
  return "bad_request";
}

std::string DescribeWait(const PeerWait& w) {
  std::string s = "step " + std::to_string(w.step) + ": waiting for " + w.peer + " for " +
                  std::to_string(static_cast<int64_t>(w.waited_s)) + " s (" +
                  (w.peer_alive ? "alive" : "link down");
  if (w.peer_step) s += ", at step " + std::to_string(*w.peer_step);
  return s + ")";
}

const char* AuctionStateName(AuctionResult::State state) {
  switch (state) {
    case AuctionResult::State::kPending: return "pending";
    case AuctionResult::State::kAssigned: return "assigned";
    case AuctionResult::State::kUnassigned: return "unassigned";
    case AuctionResult::State::kAborted: return "aborted";
    case AuctionResult::State::kMissed: return "missed";
  }
  return "pending";
}

const char* AuctionEventName(AuctionEvent::Kind kind) {
  switch (kind) {
    case AuctionEvent::Kind::kSubmitted: return "submitted";
    case AuctionEvent::Kind::kStarted: return "started";
    case AuctionEvent::Kind::kRetried: return "retried";
    case AuctionEvent::Kind::kResult: return "result";
  }
  return "result";
}

namespace {

ApiError Bad(std::string message) { return {ApiErrorCode::kBadRequest, std::move(message)}; }

// The id for messages: only ever called on ids that passed ValidateAuctionId.
std::optional<ApiError> AuctionField(const Json& request, std::string* out) {
  const auto it = request.find("auction");
  if (it == request.end()) return Bad("missing field \"auction\"");
  if (!it->is_string()) return Bad("field \"auction\" must be a string");
  const std::string& id = it->get_ref<const std::string&>();
  if (auto error = ValidateAuctionId(id)) return error;
  *out = id;
  return std::nullopt;
}

// Copies the values out, then overwrites them in `request` so that the parse tree does not
// free memory still holding a robot's row (the server wipes its line buffers likewise).
std::variant<ApiRequest, ApiError> ParseSubmit(Json& request) {
  SubmitRequest s;
  if (auto error = AuctionField(request, &s.auction)) return *error;
  const auto values = request.find("values");
  if (values == request.end()) return Bad("missing field \"values\"");
  struct Wipe {
    Json& array;
    ~Wipe() {
      if (!array.is_array()) return;
      for (Json& v : array) {
        if (v.is_number()) v = 0;
      }
    }
  } wipe{*values};
  if (!values->is_array()) return Bad("field \"values\" must be an array of integers");
  s.values.reserve(values->size());
  for (size_t i = 0; i < values->size(); ++i) {
    const Json& v = (*values)[i];
    const std::string where = "value " + std::to_string(i + 1) + " of " +
                              std::to_string(values->size());
    if (v.is_number_unsigned()) {
      if (v.get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
        return ApiError{ApiErrorCode::kOutOfRange, where + " is outside the 64-bit range"};
      }
      s.values.push_back(static_cast<int64_t>(v.get<uint64_t>()));
    } else if (v.is_number_integer()) {
      s.values.push_back(v.get<int64_t>());
    } else if (const double d = v.is_number_float() ? v.get<double>() : 0;
               std::isfinite(d) && std::floor(d) == d && std::fabs(d) >= 0x1p63) {
      // An integer of 2^64 or more (or below -2^63) reaches here as a double.
      return ApiError{ApiErrorCode::kOutOfRange, where + " is outside the 64-bit range"};
    } else {
      return Bad(where + " is not an integer");
    }
  }
  if (const auto tasks = request.find("tasks"); tasks != request.end() && !tasks->is_null()) {
    if (!tasks->is_array()) return Bad("field \"tasks\" must be an array of strings");
    for (size_t i = 0; i < tasks->size(); ++i) {
      const Json& t = (*tasks)[i];
      const std::string where =
          "task name " + std::to_string(i + 1) + " of " + std::to_string(tasks->size());
      if (!t.is_string()) return Bad(where + " is not a string");
      const std::string& name = t.get_ref<const std::string&>();
      if (auto problem = TaskNameProblem(name)) return Bad(where + " " + *problem);
      s.task_names.push_back(name);
    }
  }
  if (const auto bits = request.find("value_bits"); bits != request.end() && !bits->is_null()) {
    if (!bits->is_number_integer()) return Bad("field \"value_bits\" must be an integer");
    const int64_t b = bits->is_number_unsigned()
                          ? static_cast<int64_t>(std::min<uint64_t>(bits->get<uint64_t>(), 1000))
                          : bits->get<int64_t>();
    if (b < kMinValueBits || b > kMaxValueBits) {
      return ApiError{ApiErrorCode::kOutOfRange, "field \"value_bits\" must be " +
                                                     std::to_string(kMinValueBits) + " to " +
                                                     std::to_string(kMaxValueBits)};
    }
    s.value_bits = static_cast<int>(b);
  }
  return ApiRequest(std::move(s));
}

std::variant<ApiRequest, ApiError> ParseResult(const Json& request) {
  ResultRequest r;
  if (auto error = AuctionField(request, &r.auction)) return *error;
  if (const auto wait = request.find("wait"); wait != request.end() && !wait->is_null()) {
    if (!wait->is_number()) return Bad("field \"wait\" must be a number of seconds");
    const double seconds = wait->get<double>();
    if (!std::isfinite(seconds) || seconds < 0 || seconds > kMaxWaitSeconds) {
      return Bad("field \"wait\" must be in [0, 3600] seconds");
    }
    r.wait = std::chrono::milliseconds(static_cast<int64_t>(std::ceil(seconds * 1000)));
  }
  return ApiRequest(std::move(r));
}

OrderedJson SummaryJson(const AuctionSummary& s) {
  OrderedJson j = {{"id", s.id}, {"tasks", s.tasks}};
  j["value_range"] = s.value_bits > 0 ? "given" : "derived";
  if (s.value_bits > 0) j["value_bits"] = s.value_bits;
  j["not_ready"] = s.not_ready;
  if (s.stage.empty()) {  // waiting or queued
    j["absent"] = s.absent;
    j["ready"] = s.ready;
  } else {
    j["stage"] = s.stage;
    j["participants"] = s.participants;
    j["threshold"] = s.threshold;
    j["attempt"] = s.attempt;
    const RunningProgress& p = s.progress;
    OrderedJson progress = {{"elapsed_s", std::round(p.elapsed_s * 10) / 10},
                            {"iterations", p.iterations},
                            {"step", p.step},
                            {"bytes_sent", p.bytes_sent}};
    if (p.rounds_per_iteration > 0) {
      progress["rounds_per_iteration"] = p.rounds_per_iteration;
      progress["bytes_per_iteration"] = p.bytes_per_iteration;
    }
    progress[p.fixed ? "fixed_iterations" : "max_iterations"] = p.max_iterations;
    j["progress"] = std::move(progress);
  }
  if (!s.retries.empty()) j["retries"] = s.retries;
  if (s.waiting_for) {
    const PeerWait& w = *s.waiting_for;
    j["waiting_for"] = {{"peer", w.peer},
                        {"step", w.step},
                        {"for_s", std::floor(w.waited_s)},
                        {"peer_alive", w.peer_alive},
                        {"peer_step", w.peer_step ? OrderedJson(*w.peer_step) : OrderedJson()},
                        {"text", DescribeWait(w)}};
  }
  return j;
}

std::string Line(const OrderedJson& j) {
  return j.dump(-1, ' ', false, nlohmann::detail::error_handler_t::replace) + "\n";
}

}  // namespace

std::optional<ApiError> ValidateAuctionId(std::string_view id) {
  if (auto problem = AuctionIdProblem(id)) {
    return ApiError{ApiErrorCode::kBadAuctionId, std::move(*problem)};
  }
  return std::nullopt;
}

std::variant<ApiRequest, ApiError> ParseRequest(std::string_view line) {
  Json request = Json::parse(line.begin(), line.end(), nullptr, /*allow_exceptions=*/false);
  if (request.is_discarded()) return Bad("the request is not valid JSON");
  if (!request.is_object()) return Bad("the request must be a JSON object");
  if (const auto api = request.find("api"); api != request.end() && !api->is_null()) {
    if (!api->is_number_integer()) return Bad("field \"api\" must be an integer");
    if (api->is_number_unsigned() ? api->get<uint64_t>() != kApiVersion
                                  : api->get<int64_t>() != kApiVersion) {
      return ApiError{ApiErrorCode::kUnsupportedApi,
                      "this daemon speaks API " + std::to_string(kApiVersion) +
                          "; the request is for API " + api->dump()};
    }
  }
  const auto op = request.find("op");
  if (op == request.end()) return Bad("missing field \"op\"");
  if (!op->is_string()) return Bad("field \"op\" must be a string");
  const std::string& name = op->get_ref<const std::string&>();
  if (name == "submit") return ParseSubmit(request);
  if (name == "result") return ParseResult(request);
  if (name == "withdraw") {
    WithdrawRequest w;
    if (auto error = AuctionField(request, &w.auction)) return *error;
    return ApiRequest(std::move(w));
  }
  if (name == "status") return ApiRequest(StatusRequest{});
  if (name == "watch") {
    WatchRequest w;
    if (const auto a = request.find("auction"); a != request.end() && !a->is_null()) {
      std::string id;
      if (auto error = AuctionField(request, &id)) return *error;
      w.auction = std::move(id);
    }
    return ApiRequest(std::move(w));
  }
  return ApiError{ApiErrorCode::kUnknownOp,
                  "unknown op (expected submit, withdraw, result, status or watch)"};
}

std::string EncodeError(const ApiError& error) {
  return Line({{"ok", false},
               {"api", kApiVersion},
               {"error", {{"code", ApiErrorName(error.code)}, {"message", error.message}}}});
}

std::string EncodeAck(std::string_view auction, std::string_view state) {
  return Line({{"ok", true}, {"api", kApiVersion}, {"auction", auction}, {"state", state}});
}

namespace {

// The fields of a result after "auction": state, task, reason, participants, attempts.
void ResultFields(const AuctionResult& result, OrderedJson& j) {
  j["state"] = AuctionStateName(result.state);
  if (result.state == AuctionResult::State::kAssigned && result.task.has_value()) {
    j["task"] = *result.task;
    if (!result.task_name.empty()) j["task_name"] = result.task_name;
  } else {
    j["task"] = nullptr;
  }
  if (result.state == AuctionResult::State::kAborted ||
      result.state == AuctionResult::State::kMissed) {
    j["reason"] = result.reason;
  }
  if (!result.participants.empty()) j["participants"] = result.participants;
  if (result.attempts > 0) j["attempts"] = result.attempts;
}

}  // namespace

std::string EncodeResult(std::string_view auction, const AuctionResult& result) {
  OrderedJson j = {{"ok", true}, {"api", kApiVersion}, {"auction", auction}};
  ResultFields(result, j);
  return Line(j);
}

std::string EncodeWatching(const std::optional<std::string>& auction) {
  OrderedJson j = {{"ok", true}, {"api", kApiVersion}, {"watching", true}};
  if (auction) j["auction"] = *auction;
  return Line(j);
}

std::string EncodeEvent(const AuctionEvent& e) {
  OrderedJson j = {{"ok", true},
                   {"api", kApiVersion},
                   {"event", AuctionEventName(e.kind)},
                   {"auction", e.auction}};
  switch (e.kind) {
    case AuctionEvent::Kind::kSubmitted:
      j["tasks"] = e.tasks;
      break;
    case AuctionEvent::Kind::kStarted:
      j["tasks"] = e.tasks;
      j["attempt"] = e.attempt;
      j["participants"] = e.participants;
      break;
    case AuctionEvent::Kind::kRetried:
      j["attempt"] = e.attempt;
      j["reason"] = e.reason;
      break;
    case AuctionEvent::Kind::kResult:
      ResultFields(e.result, j);
      break;
  }
  return Line(j);
}

std::string EncodeStatus(const ServiceStatus& status, std::string_view version) {
  OrderedJson peers = OrderedJson::array();
  for (const PeerStatus& p : status.peers) {
    OrderedJson e = {{"id", p.id}, {"role", PeerRoleName(p.role)},
                     {"link", !p.linked ? "none" : p.link_up ? "up" : "down"}};
    if (p.committee >= 0) e["committee"] = p.committee == 1;
    if (!p.last_error.empty()) e["last_error"] = p.last_error;
    peers.push_back(std::move(e));
  }
  OrderedJson queued = OrderedJson::array(), waiting = OrderedJson::array();
  for (const AuctionSummary& s : status.queued) queued.push_back(SummaryJson(s));
  for (const AuctionSummary& s : status.waiting) waiting.push_back(SummaryJson(s));
  OrderedJson last = nullptr;
  if (status.last.has_value()) {
    const LastAuction& l = *status.last;
    last = {{"id", l.id},
            {"state", l.state},
            {"iterations", l.iterations},
            {"value_bits", l.value_bits > 0 ? OrderedJson(l.value_bits) : OrderedJson()},
            {"rounds", l.rounds},
            {"bytes_sent", l.bytes_sent},
            {"prf_bytes", l.prf_bytes},
            {"prg_bytes", l.prg_bytes},
            {"duration_ms", l.duration_ms},
            {"participants", l.participants},
            {"threshold", l.threshold},
            {"attempts", l.attempts}};
    if (!l.reason.empty()) last["reason"] = l.reason;
  }
  OrderedJson j = {{"ok", true},
                   {"api", kApiVersion},
                   {"version", version},
                   {"peer", status.committee.empty()
                                ? OrderedJson{{"id", status.self_id},
                                              {"role", PeerRoleName(status.role)}}
                                : OrderedJson{{"id", status.self_id},
                                              {"role", PeerRoleName(status.role)},
                                              {"committee", status.committee}}},
                   {"peers", std::move(peers)},
                   {"quorum", status.committee_members > 0
                                  ? OrderedJson{{"members", status.committee_quorum},
                                                {"of_members", status.committee_members},
                                                {"gather_ms", status.gather_ms}}
                                  : OrderedJson{{"robots", status.quorum},
                                                {"of", status.registered_robots},
                                                {"gather_ms", status.gather_ms}}},
                   {"running", status.running ? SummaryJson(*status.running) : OrderedJson(nullptr)},
                   {"queued", std::move(queued)},
                   {"waiting", std::move(waiting)},
                   {"last_auction", std::move(last)}};
  return Line(j);
}

}  // namespace privauctiond
