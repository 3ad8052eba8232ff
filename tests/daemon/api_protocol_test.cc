// The local API's wire format: requests, responses, auction ids, and a fuzz run that never
// crashes and always yields a response.
#include "privauctiond/api_protocol.h"

#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace privauctiond {
namespace {

using Json = nlohmann::json;

ApiError ErrorOf(const std::string& line) {
  auto r = ParseRequest(line);
  EXPECT_TRUE(std::holds_alternative<ApiError>(r)) << line;
  return std::holds_alternative<ApiError>(r) ? std::get<ApiError>(r) : ApiError{};
}

ApiRequest RequestOf(const std::string& line) {
  auto r = ParseRequest(line);
  EXPECT_TRUE(std::holds_alternative<ApiRequest>(r))
      << line << ": " << (std::holds_alternative<ApiError>(r) ? std::get<ApiError>(r).message : "");
  return std::holds_alternative<ApiRequest>(r) ? std::get<ApiRequest>(r) : ApiRequest{};
}

TEST(ApiProtocolTest, Submit) {
  ApiRequest r = RequestOf(R"({"op":"submit","auction":"a-1.x_Y","values":[-5,0,32767],"extra":1})");
  ASSERT_TRUE(std::holds_alternative<SubmitRequest>(r));
  const auto& s = std::get<SubmitRequest>(r);
  EXPECT_EQ(s.auction, "a-1.x_Y");
  EXPECT_EQ(s.values, (std::vector<int64_t>{-5, 0, 32767}));
  EXPECT_TRUE(s.task_names.empty());
  EXPECT_EQ(s.client.pid, -1);

  r = RequestOf(R"({"op":"submit","auction":"a","values":[1,2],"tasks":["north","south"]})");
  EXPECT_EQ(std::get<SubmitRequest>(r).task_names, (std::vector<std::string>{"north", "south"}));
  // Lengths are the service's to judge (max_tasks), so an empty row parses.
  r = RequestOf(R"({"op":"submit","auction":"a","values":[]})");
  EXPECT_TRUE(std::get<SubmitRequest>(r).values.empty());
  EXPECT_FALSE(std::get<SubmitRequest>(r).value_bits.has_value());  // the fleet's
}

// Issue 24: the auction's value range, public metadata of the submit. The parser checks its type
// and the absolute range 2..40; the fleet's ceiling is the service's rule.
TEST(ApiProtocolTest, SubmitValueBits) {
  ApiRequest r = RequestOf(R"({"op":"submit","auction":"a","values":[1,2],"value_bits":9})");
  EXPECT_EQ(std::get<SubmitRequest>(r).value_bits, 9);
  r = RequestOf(R"({"op":"submit","auction":"a","values":[1],"value_bits":2})");
  EXPECT_EQ(std::get<SubmitRequest>(r).value_bits, 2);
  r = RequestOf(R"({"op":"submit","auction":"a","values":[1],"value_bits":40})");
  EXPECT_EQ(std::get<SubmitRequest>(r).value_bits, 40);
  r = RequestOf(R"({"op":"submit","auction":"a","values":[1],"value_bits":null})");
  EXPECT_FALSE(std::get<SubmitRequest>(r).value_bits.has_value());
  for (const char* bad : {"1", "0", "-9", "41", "18446744073709551615", "-9223372036854775808"}) {
    const ApiError e = ErrorOf(std::string(R"({"op":"submit","auction":"a","values":[1],)") +
                               "\"value_bits\":" + bad + "}");
    EXPECT_EQ(e.code, ApiErrorCode::kOutOfRange) << bad;
    EXPECT_EQ(e.message, "field \"value_bits\" must be 2 to 40") << bad;
  }
  for (const char* bad : {"9.5", "\"9\"", "[9]", "true"}) {
    const ApiError e = ErrorOf(std::string(R"({"op":"submit","auction":"a","values":[1],)") +
                               "\"value_bits\":" + bad + "}");
    EXPECT_EQ(e.code, ApiErrorCode::kBadRequest) << bad;
    EXPECT_EQ(e.message, "field \"value_bits\" must be an integer") << bad;
  }
}

TEST(ApiProtocolTest, OtherOps) {
  ApiRequest r = RequestOf(R"({"op":"withdraw","auction":"a7"})");
  EXPECT_EQ(std::get<WithdrawRequest>(r).auction, "a7");
  r = RequestOf(R"({"op":"result","auction":"a7"})");
  EXPECT_EQ(std::get<ResultRequest>(r).wait.count(), 0);
  r = RequestOf(R"({"op":"result","auction":"a7","wait":1.5})");
  EXPECT_EQ(std::get<ResultRequest>(r).wait.count(), 1500);
  r = RequestOf(R"({"op":"result","auction":"a7","wait":3600})");
  EXPECT_EQ(std::get<ResultRequest>(r).wait.count(), 3600000);
  r = RequestOf("  {\"op\":\"status\"}\r");
  EXPECT_TRUE(std::holds_alternative<StatusRequest>(r));
}

// doc/api.md, "Versions": a request may name the API it was written for; another is refused.
TEST(ApiProtocolTest, ApiVersions) {
  EXPECT_TRUE(std::holds_alternative<StatusRequest>(RequestOf(R"({"op":"status","api":1})")));
  EXPECT_TRUE(std::holds_alternative<StatusRequest>(RequestOf(R"({"op":"status","api":null})")));
  for (const char* other : {"2", "0", "-1", "18446744073709551615"}) {
    const ApiError e = ErrorOf(std::string(R"({"op":"status","api":)") + other + "}");
    EXPECT_EQ(e.code, ApiErrorCode::kUnsupportedApi) << other;
    EXPECT_EQ(e.message, std::string("this daemon speaks API 1; the request is for API ") + other);
  }
  EXPECT_EQ(ErrorOf(R"({"op":"status","api":"1"})").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf(R"({"op":"status","api":1.5})").code, ApiErrorCode::kBadRequest);
  // Checked before the op: a client of another version learns that first.
  EXPECT_EQ(ErrorOf(R"({"op":"watch","api":2})").code, ApiErrorCode::kUnsupportedApi);
  EXPECT_NE(EncodeError({ApiErrorCode::kUnsupportedApi, "x"}).find("\"api\":1"),
            std::string::npos);
}

TEST(ApiProtocolTest, Errors) {
  EXPECT_EQ(ErrorOf("").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf("not json").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf("[1,2]").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf(R"({"auction":"a"})").message, "missing field \"op\"");
  EXPECT_EQ(ErrorOf(R"({"op":3})").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf(R"({"op":"bid"})").code, ApiErrorCode::kUnknownOp);
  EXPECT_EQ(ErrorOf(R"({"op":"submit","values":[1]})").message, "missing field \"auction\"");
  EXPECT_EQ(ErrorOf(R"({"op":"submit","auction":7,"values":[1]})").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf(R"({"op":"submit","auction":"a"})").message, "missing field \"values\"");
  EXPECT_EQ(ErrorOf(R"({"op":"submit","auction":"a","values":5})").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf(R"({"op":"submit","auction":"a","values":[1,2.5]})").message,
            "value 2 of 2 is not an integer");
  EXPECT_EQ(ErrorOf(R"({"op":"submit","auction":"a","values":[1,"2"]})").code,
            ApiErrorCode::kBadRequest);
  const ApiError big = ErrorOf(R"({"op":"submit","auction":"a","values":[18446744073709551615]})");
  EXPECT_EQ(big.code, ApiErrorCode::kOutOfRange);
  EXPECT_EQ(big.message.find("18446744073709551615"), std::string::npos) << big.message;
  // 2^64 and beyond, and below -2^63, arrive as doubles: still out_of_range, not bad_request.
  for (const char* huge : {"18446744073709551616", "-9223372036854775809", "1e30",
                           "-123456789012345678901234567890"}) {
    const ApiError e = ErrorOf(std::string(R"({"op":"submit","auction":"a","values":[1,)") +
                               huge + "]}");
    EXPECT_EQ(e.code, ApiErrorCode::kOutOfRange) << huge;
    EXPECT_EQ(e.message, "value 2 of 2 is outside the 64-bit range") << huge;
  }
  EXPECT_EQ(ErrorOf(R"({"op":"submit","auction":"a","values":[1e3]})").code,
            ApiErrorCode::kBadRequest);  // in range but not written as an integer
  EXPECT_EQ(ErrorOf(R"({"op":"submit","auction":"a","values":[1],"tasks":"x"})").code,
            ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf(R"({"op":"submit","auction":"a","values":[1],"tasks":[""]})").code,
            ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf(R"({"op":"result","auction":"a","wait":-1})").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf(R"({"op":"result","auction":"a","wait":3601})").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf(R"({"op":"result","auction":"a","wait":"5"})").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf(R"({"op":"withdraw"})").code, ApiErrorCode::kBadRequest);
  EXPECT_EQ(ErrorOf("{\"op\":\"status\",\"x\":\"\xff\"}").code, ApiErrorCode::kBadRequest);
}

TEST(ApiProtocolTest, ErrorMessagesNeverQuoteValues) {
  const ApiError e = ErrorOf(R"({"op":"submit","auction":"a","values":[123456789,987654321.5]})");
  EXPECT_EQ(e.message.find("123456789"), std::string::npos);
  EXPECT_EQ(e.message.find("987654321"), std::string::npos);
}

TEST(ApiProtocolTest, AuctionIds) {
  EXPECT_FALSE(ValidateAuctionId("a"));
  EXPECT_FALSE(ValidateAuctionId(std::string(64, 'x')));
  EXPECT_FALSE(ValidateAuctionId("Az09._-"));
  for (const std::string& bad : {std::string(), std::string(65, 'x'), std::string("a b"),
                                std::string("a/b"), std::string("ä"), std::string("a\nb"),
                                std::string("a\0b", 3), std::string("a]"), std::string("a=b")}) {
    auto e = ValidateAuctionId(bad);
    ASSERT_TRUE(e.has_value()) << bad;
    EXPECT_EQ(e->code, ApiErrorCode::kBadAuctionId);
  }
  EXPECT_EQ(ErrorOf(R"({"op":"result","auction":"a b"})").code, ApiErrorCode::kBadAuctionId);
  EXPECT_EQ(ErrorOf(R"({"op":"result","auction":""})").code, ApiErrorCode::kBadAuctionId);
}

TEST(ApiProtocolTest, EncodeResponses) {
  EXPECT_EQ(EncodeAck("a1", "accepted"), "{\"ok\":true,\"api\":1,\"auction\":\"a1\",\"state\":\"accepted\"}\n");
  EXPECT_EQ(EncodeError({ApiErrorCode::kOutOfRange, "value 3 of 5 is outside"}),
            "{\"ok\":false,\"api\":1,\"error\":{\"code\":\"out_of_range\",\"message\":\"value 3 of 5 is "
            "outside\"}}\n");
  AuctionResult r;
  EXPECT_EQ(EncodeResult("a1", r), "{\"ok\":true,\"api\":1,\"auction\":\"a1\",\"state\":\"pending\",\"task\":null}\n");
  r.state = AuctionResult::State::kAssigned;
  r.task = 2;
  r.task_name = "ride-2";
  EXPECT_EQ(EncodeResult("a1", r),
            "{\"ok\":true,\"api\":1,\"auction\":\"a1\",\"state\":\"assigned\",\"task\":2,\"task_name\":\"ride-2\"}\n");
  r = {};
  r.state = AuctionResult::State::kUnassigned;
  EXPECT_EQ(EncodeResult("a1", r), "{\"ok\":true,\"api\":1,\"auction\":\"a1\",\"state\":\"unassigned\",\"task\":null}\n");
  r.state = AuctionResult::State::kAborted;
  r.reason = "peer robot-03 lost";
  EXPECT_EQ(EncodeResult("a1", r), "{\"ok\":true,\"api\":1,\"auction\":\"a1\",\"state\":\"aborted\",\"task\":null,"
                                   "\"reason\":\"peer robot-03 lost\"}\n");
  // Not valid UTF-8 (a task name from elsewhere): replaced, never a throw.
  EXPECT_NO_THROW(EncodeError({ApiErrorCode::kBadRequest, "\xff\xfe"}));
}

TEST(ApiProtocolTest, EncodeStatus) {
  ServiceStatus s;
  s.self_id = "robot-01";
  s.peers.push_back({"robot-02", PeerRole::kRobot, true, ""});
  s.peers.push_back({"helper-01", PeerRole::kHelper, false, "connection refused"});
  s.running = AuctionSummary{"a7", 5, {}, PeerWait{"robot-04", 303, 12.7, true, 301},
                             "auction", 9, {}, 0, {"robot-01", "robot-02", "helper-01"}, 1, 2,
                             {"attempt 1: peer robot-03 lost"},
                             RunningProgress{12.34, 5, 420, 1200000, 84, 300000, 10000, false}};
  s.waiting.push_back({"a9", 5, {"robot-03"}, {}, {}, 0, {"robot-03"}, 2, {}, 0, 0, {}, {}});
  s.last = LastAuction{"a6", "finished", 9, 180, 1234567, 812.5, "", 456000, 7890, 8,
                       {"robot-01", "robot-02", "helper-01"}, 1, 2};
  s.quorum = 2;
  s.registered_robots = 3;
  s.gather_ms = 3000;
  const std::string line = EncodeStatus(s, "0.1.0");
  ASSERT_EQ(line.back(), '\n');
  EXPECT_EQ(line.find('\n'), line.size() - 1);
  const Json j = Json::parse(line);
  EXPECT_EQ(j["ok"], true);
  EXPECT_EQ(j["version"], "0.1.0");
  EXPECT_EQ(j["peer"]["id"], "robot-01");
  EXPECT_EQ(j["peer"]["role"], "robot");
  EXPECT_EQ(j["peers"][0]["link"], "up");
  EXPECT_FALSE(j["peers"][0].contains("last_error"));
  EXPECT_EQ(j["peers"][1]["role"], "helper");
  EXPECT_EQ(j["peers"][1]["last_error"], "connection refused");
  EXPECT_EQ(j["running"]["id"], "a7");
  EXPECT_EQ(j["running"]["value_bits"], 9);
  EXPECT_EQ(j["running"]["value_range"], "given");
  EXPECT_FALSE(j["waiting"][0].contains("value_bits"));  // 0: derived when it runs
  EXPECT_EQ(j["waiting"][0]["value_range"], "derived");
  EXPECT_EQ(j["last_auction"]["value_bits"], 8);  // what it ran at
  EXPECT_EQ(j["running"]["waiting_for"]["peer"], "robot-04");
  EXPECT_EQ(j["running"]["waiting_for"]["step"], 303);
  EXPECT_EQ(j["running"]["waiting_for"]["for_s"], 12);
  EXPECT_EQ(j["running"]["waiting_for"]["peer_alive"], true);
  EXPECT_EQ(j["running"]["waiting_for"]["peer_step"], 301);
  EXPECT_EQ(j["running"]["waiting_for"]["text"],
            "step 303: waiting for robot-04 for 12 s (alive, at step 301)");
  EXPECT_EQ(j["running"]["stage"], "auction");
  // Progress (issue 26): elapsed, iterations, step and bytes so far, the exact per-iteration
  // cost; waiting auctions have none.
  EXPECT_EQ(j["running"]["progress"]["elapsed_s"], 12.3);
  EXPECT_EQ(j["running"]["progress"]["iterations"], 5);
  EXPECT_EQ(j["running"]["progress"]["step"], 420);
  EXPECT_EQ(j["running"]["progress"]["bytes_sent"], 1200000);
  EXPECT_EQ(j["running"]["progress"]["rounds_per_iteration"], 84);
  EXPECT_EQ(j["running"]["progress"]["bytes_per_iteration"], 300000);
  EXPECT_EQ(j["running"]["progress"]["max_iterations"], 10000);
  EXPECT_FALSE(j["running"]["progress"].contains("fixed_iterations"));
  EXPECT_FALSE(j["waiting"][0].contains("progress"));
  EXPECT_FALSE(j["waiting"][0].contains("waiting_for"));
  EXPECT_FALSE(j["waiting"][0].contains("stage"));
  EXPECT_TRUE(j["queued"].is_array());
  EXPECT_EQ(j["waiting"][0]["not_ready"][0], "robot-03");
  EXPECT_EQ(j["last_auction"]["rounds"], 180);
  EXPECT_EQ(j["last_auction"]["duration_ms"], 812.5);
  EXPECT_EQ(j["last_auction"]["prf_bytes"], 456000);
  EXPECT_EQ(j["last_auction"]["prg_bytes"], 7890);
  EXPECT_FALSE(j["last_auction"].contains("reason"));
  EXPECT_EQ(line.rfind("{\"ok\":true,\"api\":1,\"version\"", 0), 0u) << line;
  // Participants, quorum and retries (issue 25).
  EXPECT_EQ(j["quorum"]["robots"], 2);
  EXPECT_EQ(j["quorum"]["of"], 3);
  EXPECT_EQ(j["quorum"]["gather_ms"], 3000);
  EXPECT_EQ(j["running"]["participants"].size(), 3u);
  EXPECT_EQ(j["running"]["threshold"], 1);
  EXPECT_EQ(j["running"]["attempt"], 2);
  EXPECT_EQ(j["running"]["retries"][0], "attempt 1: peer robot-03 lost");
  EXPECT_FALSE(j["running"].contains("absent"));
  EXPECT_EQ(j["waiting"][0]["absent"][0], "robot-03");
  EXPECT_EQ(j["waiting"][0]["ready"], 2);
  EXPECT_FALSE(j["waiting"][0].contains("participants"));
  EXPECT_EQ(j["last_auction"]["participants"][2], "helper-01");
  EXPECT_EQ(j["last_auction"]["threshold"], 1);
  EXPECT_EQ(j["last_auction"]["attempts"], 2);

  ServiceStatus empty;
  const Json e = Json::parse(EncodeStatus(empty, "x"));
  EXPECT_TRUE(e["running"].is_null());
  EXPECT_TRUE(e["last_auction"].is_null());
  empty.last = LastAuction{"c1", "finished", 3, 40, 200, 9.0, "", 0, 0, 0, {}, 0, 0};  // a client
  EXPECT_TRUE(Json::parse(EncodeStatus(empty, "x"))["last_auction"]["value_bits"].is_null());
}

TEST(ApiProtocolTest, DescribeWait) {
  EXPECT_EQ(DescribeWait(PeerWait{"p00", 303, 12.2, true, 301}),
            "step 303: waiting for p00 for 12 s (alive, at step 301)");
  EXPECT_EQ(DescribeWait(PeerWait{"robot-02", 7, 0.4, false, std::nullopt}),
            "step 7: waiting for robot-02 for 0 s (link down)");
}

TEST(ApiProtocolTest, Names) {
  EXPECT_STREQ(ApiErrorName(ApiErrorCode::kTooLarge), "too_large");
  EXPECT_STREQ(ApiErrorName(ApiErrorCode::kShuttingDown), "shutting_down");
  EXPECT_STREQ(ApiErrorName(ApiErrorCode::kTaskListMismatch), "task_list_mismatch");
  EXPECT_STREQ(ApiErrorName(ApiErrorCode::kValueBitsMismatch), "value_bits_mismatch");
  EXPECT_STREQ(AuctionStateName(AuctionResult::State::kUnassigned), "unassigned");
}

// Random bytes, random JSON-ish tokens and mutations of valid requests: every line gives a
// request or an error, and every response encodes to one line of valid JSON.
TEST(ApiProtocolTest, FuzzNeverCrashesAndAlwaysAnswers) {
  std::mt19937_64 rng(20240501);  // fixed seed: reproducible
  const std::vector<std::string> seeds = {
      R"({"op":"submit","auction":"a1","values":[1,-2,3],"tasks":["x","y","z"]})",
      R"({"op":"submit","auction":"a1","values":[1,-2],"value_bits":9})",
      R"({"op":"result","auction":"a1","wait":2.5})",
      R"({"op":"withdraw","auction":"a1"})",
      R"({"op":"status"})",
  };
  const std::vector<std::string> tokens = {
      "{", "}", "[", "]", ",", ":", "\"op\"", "\"submit\"", "\"result\"", "\"values\"",
      "\"auction\"", "\"wait\"", "\"tasks\"", "\"a1\"", "-1", "1e309", "18446744073709551616",
      "-9223372036854775809", "0.5", "null", "true", "\"\\u0000\"", "\"\\ud800\"", "\xff", " "};
  const auto byte = [&] { return static_cast<char>(rng() & 0xff); };
  size_t requests = 0, errors = 0;
  constexpr int kRuns = 100000;
  for (int i = 0; i < kRuns; ++i) {
    std::string line;
    switch (i % 4) {
      case 0:  // random bytes
        for (size_t n = rng() % 200; n > 0; --n) line += byte();
        break;
      case 1:  // token soup
        for (size_t n = rng() % 40; n > 0; --n) line += tokens[rng() % tokens.size()];
        break;
      case 2:
      case 3: {  // mutated seed; every 100th line instead nests deeply (up to a whole line)
        if (i % 100 == 3) {
          line = std::string(rng() % 32768, '[') + std::string(rng() % 32768, ']');
          break;
        }
        line = seeds[rng() % seeds.size()];
        for (size_t n = 1 + rng() % 4; n > 0; --n) {
          const size_t at = rng() % line.size();
          switch (rng() % 3) {
            case 0: line[at] = byte(); break;
            case 1: line.erase(at, 1 + rng() % 3); break;
            default: line.insert(at, tokens[rng() % tokens.size()]); break;
          }
          if (line.empty()) line = "{";
        }
        break;
      }
    }
    auto r = ParseRequest(line);
    std::string response;
    if (auto* e = std::get_if<ApiError>(&r)) {
      ++errors;
      response = EncodeError(*e);
    } else {
      ++requests;
      response = EncodeAck("a", "ok");
    }
    ASSERT_FALSE(response.empty());
    ASSERT_EQ(response.find('\n'), response.size() - 1);
    ASSERT_TRUE(Json::accept(response)) << response;
  }
  EXPECT_EQ(requests + errors, static_cast<size_t>(kRuns));
  EXPECT_GT(errors, 0u);
  EXPECT_GT(requests, 0u);  // some mutations stay valid
  std::printf("fuzz: %zu lines parsed as requests, %zu as errors\n", requests, errors);
}

}  // namespace
}  // namespace privauctiond
