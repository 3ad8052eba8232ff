// Every error code the API sends is an ApiErrorCode, and doc/api.md's table lists each one.
// Issue 23: the server sent "timeout" from a string of its own, outside ApiErrorCode.
#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "privauctiond/api_protocol.h"
#include "privauctiond/api_types.h"

namespace privauctiond {
namespace {

// Every code, in the enum's order.
const std::vector<ApiErrorCode> kAllCodes = {
    ApiErrorCode::kBadRequest,       ApiErrorCode::kTooLarge,        ApiErrorCode::kUnknownOp,
    ApiErrorCode::kBadAuctionId,     ApiErrorCode::kWrongLength,     ApiErrorCode::kOutOfRange,
    ApiErrorCode::kTaskListMismatch, ApiErrorCode::kValueBitsMismatch,
    ApiErrorCode::kAlreadySubmitted,
    ApiErrorCode::kAuctionRunning,   ApiErrorCode::kAuctionFinished, ApiErrorCode::kNotARobot,
    ApiErrorCode::kUnknownAuction,   ApiErrorCode::kBusy,            ApiErrorCode::kShuttingDown,
    ApiErrorCode::kTimeout,          ApiErrorCode::kUnsupportedApi,
};

TEST(ApiErrorCodesTest, TimeoutIsACode) {
  EXPECT_STREQ(ApiErrorName(ApiErrorCode::kTimeout), "timeout");
  EXPECT_EQ(EncodeError({ApiErrorCode::kTimeout, "idle for 60 s (no request); closing the "
                                                 "connection"}),
            "{\"ok\":false,\"api\":1,\"error\":{\"code\":\"timeout\",\"message\":\"idle for 60 s (no "
            "request); closing the connection\"}}\n");
}

TEST(ApiErrorCodesTest, NamesAreDistinctAndDocumented) {
  std::ifstream in(std::string(PRIVAUCTION_SOURCE_DIR) + "/doc/api.md");
  ASSERT_TRUE(in) << "doc/api.md";
  std::ostringstream doc;
  doc << in.rdbuf();
  std::vector<std::string> seen;
  for (ApiErrorCode code : kAllCodes) {
    const std::string name = ApiErrorName(code);
    EXPECT_EQ(std::count(seen.begin(), seen.end(), name), 0) << name;
    seen.push_back(name);
    EXPECT_NE(doc.str().find("| `" + name + "` |"), std::string::npos)
        << "doc/api.md's table of error codes lacks " << name;
  }
}

}  // namespace
}  // namespace privauctiond
