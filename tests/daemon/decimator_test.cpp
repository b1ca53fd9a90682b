// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include "quatd/daemon/decimator.hpp"

namespace quatd::daemon {
namespace {

int count_accepted(Decimator& d, double input_hz, double seconds, std::int64_t start_ns = 0) {
  int n = 0;
  const auto samples = static_cast<int>(input_hz * seconds);
  for (int i = 0; i < samples; ++i)
    n += d.accept(start_ns + static_cast<std::int64_t>(i * 1e9 / input_hz)) ? 1 : 0;
  return n;
}

TEST(Decimator, ZeroRateLetsEverySampleThrough) {
  Decimator d(0.0);
  EXPECT_EQ(count_accepted(d, 1000, 1.0), 1000);
}

TEST(Decimator, IntegerRatioGivesExactlyTheRate) {
  Decimator d(100.0);
  EXPECT_EQ(count_accepted(d, 1000, 10.0), 1000);
}

TEST(Decimator, NonIntegerRatioNeverExceedsTheRate) {
  Decimator d(100.0);
  const int n = count_accepted(d, 285.714286, 10.0);
  EXPECT_LE(n, 1001);
  EXPECT_GE(n, 990);
}

TEST(Decimator, RateAboveTheInputLetsEverySampleThrough) {
  Decimator d(5000.0);
  EXPECT_EQ(count_accepted(d, 1000, 1.0), 1000);
}

TEST(Decimator, GapDoesNotCauseABurst) {
  Decimator d(10.0);
  EXPECT_TRUE(d.accept(0));
  EXPECT_TRUE(d.accept(5'000'000'000));  // 5 s later
  EXPECT_FALSE(d.accept(5'001'000'000));
  EXPECT_FALSE(d.accept(5'050'000'000));
  EXPECT_TRUE(d.accept(5'100'000'000));
}

TEST(Decimator, TimeJumpingBackRestartsTheGrid) {
  Decimator d(10.0);
  EXPECT_TRUE(d.accept(100'000'000'000));
  EXPECT_TRUE(d.accept(1'000'000'000));  // a looped replay starts again
  EXPECT_FALSE(d.accept(1'010'000'000));
}

}  // namespace
}  // namespace quatd::daemon
