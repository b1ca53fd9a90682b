// SPDX-License-Identifier: MIT
// ClockMapper on synthetic arrivals with known truth: drifting device clock, USB-like
// delivery (random latency, 1 ms frames), a device clock that restarts.
#include "quatd/drivers/serial/clock_mapper.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace quatd::drivers::serial {
namespace {

struct Arrival {
  std::int64_t dev_ns;
  std::int64_t true_host_ns;  // when the sample was taken, on the host clock
  std::int64_t host_ns;       // when it arrived
};

// A device sampling at `rate_hz` whose clock runs `skew` slow relative to the host, behind a
// link that adds 0.5 ms plus an exponential delay and delivers on 1 ms boundaries.
std::vector<Arrival> usb_like(double rate_hz, double skew, double seconds, unsigned seed) {
  std::mt19937 rng(seed);
  std::exponential_distribution<double> extra(1.0 / 2e6);  // mean 2 ms, in ns
  std::vector<Arrival> a;
  const double period = 1e9 / rate_hz;
  std::int64_t last_host = 0;
  for (int k = 0; k < static_cast<int>(seconds * rate_hz); ++k) {
    const double dev = 1e9 + k * period;
    const double true_host = 5e9 + dev * (1.0 + skew);
    double arrive = true_host + 0.5e6 + extra(rng);
    arrive = std::ceil(arrive / 1e6) * 1e6;
    const auto host = std::max(static_cast<std::int64_t>(arrive), last_host);  // in order
    last_host = host;
    a.push_back({static_cast<std::int64_t>(dev), static_cast<std::int64_t>(true_host), host});
  }
  return a;
}

TEST(ClockMapper, RemovesDeliveryJitterAndFollowsDrift) {
  for (const double skew : {0.0, 150e-6, -150e-6}) {
    const auto arrivals = usb_like(286.0, skew, 20.0, 7);
    ClockMapper m;
    double worst_raw = 0, worst_mapped = 0;
    std::int64_t prev = 0;
    for (std::size_t i = 0; i < arrivals.size(); ++i) {
      const auto& a = arrivals[i];
      const auto t = m.map(a.dev_ns, a.host_ns);
      ASSERT_LE(t, a.host_ns) << "a sample is never timed after it arrived";
      ASSERT_GT(t, prev) << "times strictly increase";
      prev = t;
      if (i < std::size_t{286} * 3) continue;  // settling: three seconds
      // The smallest possible delivery delay is 0.5 ms, so that is where the truth sits.
      const double err = static_cast<double>(t - a.true_host_ns) - 0.5e6;
      worst_mapped = std::max(worst_mapped, std::abs(err));
      worst_raw = std::max(worst_raw, std::abs(static_cast<double>(a.host_ns - a.true_host_ns)));
    }
    EXPECT_LT(worst_mapped, 1.0e6) << "skew " << skew;  // within the 1 ms delivery grain
    EXPECT_GT(worst_raw, 8e6) << "the test must actually contain jitter";
    EXPECT_NEAR(m.skew(), skew, 30e-6);
  }
}

TEST(ClockMapper, RestartsWhenTheDeviceClockGoesBack) {
  ClockMapper m;
  std::int64_t prev = 0;
  for (int k = 0; k < 100; ++k) {
    prev = m.map(1'000'000'000 + k * 1'000'000LL, 2'000'000'000 + k * 1'000'000LL + 300'000);
  }
  const auto t = m.map(5'000'000, 2'100'500'000);  // device rebooted
  EXPECT_EQ(m.resets(), 1u);
  EXPECT_GT(t, prev);
  EXPECT_LE(t, 2'100'500'000);
  const auto t2 = m.map(6'000'000, 2'101'500'000);
  EXPECT_GT(t2, t);
  EXPECT_NEAR(static_cast<double>(t2 - t), 1e6, 1.0);
}

}  // namespace
}  // namespace quatd::drivers::serial
