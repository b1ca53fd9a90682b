// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <limits>

#include "quatd/daemon/decimator.hpp"
#include "quatd/daemon/protocol.hpp"

namespace quatd::daemon {
namespace {

int count_accepted(Decimator& d, double input_hz, double seconds, std::int64_t start_ns = 0) {
  int n = 0;
  const auto samples = static_cast<int>(input_hz * seconds);
  for (int i = 0; i < samples; ++i)
    n += d.accept(start_ns + static_cast<std::int64_t>(i * 1e9 / input_hz)) ? 1 : 0;
  return n;
}

// Rates whose period does not fit 64-bit nanoseconds (the protocol refuses them, but a
// Decimator may still be made with one) once overflowed the period computation and let every
// sample through.
TEST(Decimator, TinyRatesLetTheFirstSampleThroughAndThenWaitALongPeriod) {
  for (const double hz : {1e-10, 1e-300, 5e-324}) {
    Decimator d(hz);
    EXPECT_EQ(count_accepted(d, 1000, 2.0), 1) << hz;
  }
}

TEST(Decimator, TheSlowestProtocolRateSendsOneRecordPerPeriod) {
  Decimator d(kMinWatchRateHz);
  const auto period = static_cast<std::int64_t>(1e9 / kMinWatchRateHz);
  EXPECT_TRUE(d.accept(0));
  EXPECT_FALSE(d.accept(period - 1));
  EXPECT_TRUE(d.accept(period));
}

TEST(Decimator, TimesNearTheEndOfTheClockDoNotOverflow) {
  constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
  Decimator d(kMinWatchRateHz);
  EXPECT_TRUE(d.accept(kMax - 10));
  EXPECT_FALSE(d.accept(kMax - 5));
  EXPECT_TRUE(d.accept(std::numeric_limits<std::int64_t>::min()));  // back: the grid restarts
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
