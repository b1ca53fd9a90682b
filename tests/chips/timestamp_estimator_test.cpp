// SPDX-License-Identifier: MIT
// TimestampEstimator against a synthetic chip whose oscillator is off nominal and a reader
// whose read times are late by a random amount.
#include "quatd/drivers/i2c/timestamp_estimator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace quatd::drivers::i2c {
namespace {

struct Trace {
  std::vector<std::int64_t> truth;
  std::vector<std::int64_t> est;
};

// A chip with true period `period_ns` read every `read_every_ns` (plus uniform lag in
// [0, max_lag_ns]); each read reports the samples produced up to the read time.
Trace simulate(TimestampEstimator& e, double period_ns, std::int64_t read_every_ns,
               std::int64_t max_lag_ns, double seconds, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::int64_t> lag(0, max_lag_ns);
  Trace r;
  const double t0 = 5e8;
  std::size_t produced = 0;
  for (std::int64_t t = 1'000'000'000; t < static_cast<std::int64_t>(seconds * 1e9) + 1'000'000'000;
       t += read_every_ns) {
    const std::int64_t read_ns = t + lag(rng);
    std::size_t k = 0;
    while (t0 + static_cast<double>(produced) * period_ns <= static_cast<double>(read_ns)) {
      r.truth.push_back(std::llround(t0 + static_cast<double>(produced) * period_ns));
      ++produced;
      ++k;
    }
    e.observe(read_ns, k, r.est);
  }
  return r;
}

TEST(TimestampEstimator, ConvergesToTheTrueOffNominalPeriod) {
  TimestampEstimatorParams p;
  p.nominal_period_ns = 1e6;
  TimestampEstimator e(p);
  const double true_period = 1e6 / 1.02;  // oscillator 2 % fast
  simulate(e, true_period, 1'000'000, 700'000, 6.0);
  EXPECT_NEAR(e.period_ns() / true_period, 1.0, 2e-4);
}

TEST(TimestampEstimator, ErrorStaysFarBelowTheReadJitter) {
  TimestampEstimatorParams p;
  p.nominal_period_ns = 1e6;
  TimestampEstimator e(p);
  const double true_period = 1e6 * 1.03;  // 3 % slow
  const Trace r = simulate(e, true_period, 2'000'000, 1'500'000, 8.0);
  ASSERT_EQ(r.truth.size(), r.est.size());
  double max_err = 0, sum_err = 0;
  std::size_t n = 0;
  for (std::size_t i = r.truth.size() / 2; i < r.truth.size(); ++i) {
    const double err = static_cast<double>(r.est[i] - r.truth[i]);
    max_err = std::max(max_err, std::abs(err));
    sum_err += err;
    ++n;
  }
  // Read lag is up to 1.5 ms (1.5 periods) plus batching; the estimate stays within 0.15 ms.
  EXPECT_LT(max_err, 150'000.0);
  EXPECT_LT(std::abs(sum_err / static_cast<double>(n)), 100'000.0);
}

TEST(TimestampEstimator, TimesAreStrictlyIncreasing) {
  TimestampEstimatorParams p;
  p.nominal_period_ns = 1e6;
  TimestampEstimator e(p);
  const Trace r = simulate(e, 0.97e6, 3'000'000, 2'900'000, 3.0);
  for (std::size_t i = 1; i < r.est.size(); ++i)
    ASSERT_GT(r.est[i], r.est[i - 1]) << "at " << i;
}

TEST(TimestampEstimator, RestartReanchorsAndKeepsThePeriod) {
  TimestampEstimatorParams p;
  p.nominal_period_ns = 1e6;
  TimestampEstimator e(p);
  simulate(e, 1e6 / 1.02, 1'000'000, 300'000, 4.0);
  const double before = e.period_ns();
  e.restart();
  std::vector<std::int64_t> out;
  e.observe(50'000'000'000, 3, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[2], 50'000'000'000);
  EXPECT_NEAR(static_cast<double>(out[2] - out[1]), before, 1.0);
  EXPECT_DOUBLE_EQ(e.period_ns(), before);
}

TEST(TimestampEstimator, ABaselineWithLostSamplesIsAnOutlier) {
  TimestampEstimatorParams p;
  p.nominal_period_ns = 1e6;
  TimestampEstimator e(p);
  std::vector<std::int64_t> out;
  std::int64_t t = 1'000'000'000;
  for (int i = 0; i < 500; ++i) {
    e.observe(t, 1, out);
    t += 1'000'000;
  }
  const double good = e.period_ns();
  // Half a second passes with only one sample reported: 500 samples were lost.
  t += 500'000'000;
  e.observe(t, 1, out);
  EXPECT_GE(e.outliers(), 1u);
  EXPECT_NEAR(e.period_ns(), good, good * 0.01);
}

TEST(TimestampEstimator, EdgeObservationsGiveNearlyExactTimes) {
  TimestampEstimatorParams p;
  p.nominal_period_ns = 1e6;
  TimestampEstimator e(p);
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::int64_t> edge_jitter(0, 5'000);  // 5 µs IRQ latency
  std::vector<std::int64_t> out, truth;
  const double period = 1e6 / 1.015;
  for (int i = 0; i < 4000; ++i) {
    const auto t = static_cast<std::int64_t>(1e9 + i * period);
    truth.push_back(t);
    e.observe(t + edge_jitter(rng), 1, out);
  }
  for (std::size_t i = 2000; i < out.size(); ++i)
    ASSERT_LT(std::abs(out[i] - truth[i]), 10'000) << i;
}

TEST(TimestampEstimator, EdgesOfASlowOscillatorDoNotLeaveTheEstimateBehind) {
  TimestampEstimatorParams p;
  p.nominal_period_ns = 1e6;
  TimestampEstimator e(p);
  std::vector<std::int64_t> out, truth;
  const double period = 1e6 * 1.03;  // 3 % slow: predictions run early until the period is known
  for (int i = 0; i < 3000; ++i) {
    const auto t = static_cast<std::int64_t>(1e9 + i * period);
    truth.push_back(t);
    e.observe(t, 1, out, 0.25);
  }
  double worst = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::abs(out[i] - truth[i])));
  EXPECT_LE(worst, 0.25 * period + 1);  // never more than the edge bound, even at the start
  EXPECT_LT(std::abs(out.back() - truth.back()), 1'000);
}

}  // namespace
}  // namespace quatd::drivers::i2c
