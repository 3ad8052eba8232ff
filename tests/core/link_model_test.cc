// The link model's formula on figures worked out by hand, and its input checks.
#include <gtest/gtest.h>

#include <limits>

#include "privauction/link_model.h"

namespace privauction {
namespace {

TEST(LinkModel, RoundsCostHalfTheRttAndBytesShareTheChannel) {
  const LinkModel wifi;  // 4 ms, 50 Mbit/s
  // 500 rounds at 2 ms one way: 1 s. 6.25 MB at 50 Mbit/s (6.25 MB/s): 1 s.
  EXPECT_DOUBLE_EQ(ModelledSeconds(wifi, 500, 0), 1.0);
  EXPECT_DOUBLE_EQ(ModelledSeconds(wifi, 0, 6'250'000), 1.0);
  EXPECT_DOUBLE_EQ(ModelledSeconds(wifi, 500, 6'250'000), 2.0);
  // The figure: ten parties sending 550 MB each, 500 rounds: about 15 minutes.
  EXPECT_NEAR(ModelledSeconds(wifi, 500, 10 * 550'000'000ull), 881.0, 0.5);
  const LinkModel lan{0.5, 1000};
  EXPECT_DOUBLE_EQ(ModelledSeconds(lan, 4000, 125'000'000), 1.0 + 1.0);
  EXPECT_DOUBLE_EQ(ModelledSeconds(LinkModel{0, 50}, 1000, 0), 0.0);
}

TEST(LinkModel, RefusesWhatIsNotALink) {
  EXPECT_TRUE(CheckLinkModel(LinkModel{}).ok());
  EXPECT_TRUE(CheckLinkModel(LinkModel{0, 1e6}).ok());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const LinkModel& bad : {LinkModel{-1, 50}, LinkModel{10001, 50}, LinkModel{nan, 50},
                               LinkModel{4, 0}, LinkModel{4, -3}, LinkModel{4, 2e6},
                               LinkModel{4, nan}}) {
    const Status s = CheckLinkModel(bad);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad.rtt_ms << " " << bad.mbit;
    EXPECT_NE(s.message().find("link"), std::string::npos);
  }
}

}  // namespace
}  // namespace privauction
