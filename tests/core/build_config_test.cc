// The build itself: a sanitizer build must run its asserts (no NDEBUG), or they test nothing.
#include <gtest/gtest.h>

#include <cassert>

namespace {

TEST(BuildConfig, SanitizerBuildsRunAsserts) {
#ifdef PRIVAUCTION_SANITIZE_BUILD
#ifdef NDEBUG
  FAIL() << "a sanitizer build defines NDEBUG: its asserts never run";
#else
  EXPECT_DEATH(assert(1 + 1 == 3), "1 \\+ 1 == 3");
#endif
#else
  GTEST_SKIP() << "not a sanitizer build";
#endif
}

}  // namespace
