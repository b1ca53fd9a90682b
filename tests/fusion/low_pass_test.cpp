// SPDX-License-Identifier: MIT
// The low-pass filters and the rest detector the orientation filter is built from.
#include "quatd/fusion/low_pass.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "quatd/fusion/rest_detector.hpp"

namespace quatd::fusion {
namespace {

TEST(Butterworth, StepResponseSettlesAtTheInput) {
  const auto c = butterworth_coefficients(1.0, 0.01);
  Butterworth3 f;
  Vec3 y;
  for (int i = 0; i < 5000; ++i)
    y = f.step(c, {1.0, -2.0, 3.0});
  EXPECT_NEAR(y.x, 1.0, 1e-9);
  EXPECT_NEAR(y.y, -2.0, 1e-9);
  EXPECT_NEAR(y.z, 3.0, 1e-9);
}

TEST(Butterworth, SettledFilterOutputsTheSettledValue) {
  const auto c = butterworth_coefficients(3.0, 1.0 / 285.714);
  Butterworth3 f;
  f.settle(c, {0.1, 0.2, 9.8});
  for (int i = 0; i < 10; ++i) {
    const Vec3 y = f.step(c, {0.1, 0.2, 9.8});
    EXPECT_NEAR(y.z, 9.8, 1e-12);
    EXPECT_NEAR(y.x, 0.1, 1e-12);
  }
}

TEST(Butterworth, CutOffGainIsMinusThreeDecibels) {
  // f_c = √2 / (2π τ): a sine at f_c comes out with amplitude 1/√2.
  const double tau = 0.5, dt = 0.001;
  const double fc = std::numbers::sqrt2 / (2.0 * std::numbers::pi * tau);
  const auto c = butterworth_coefficients(tau, dt);
  Butterworth3 f;
  double peak = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double y = f.step(c, {std::sin(2.0 * std::numbers::pi * fc * i * dt), 0.0, 0.0}).x;
    if (i > 100000) peak = std::max(peak, std::abs(y));
  }
  EXPECT_NEAR(peak, 1.0 / std::numbers::sqrt2, 2e-3);
}

TEST(Butterworth, ZeroTimeConstantPassesThrough) {
  const auto c = butterworth_coefficients(0.0, 0.01);
  Butterworth3 f;
  EXPECT_EQ(f.step(c, {4.0, 5.0, 6.0}), (Vec3{4.0, 5.0, 6.0}));
}

TEST(ExponentialGain, MatchesTheContinuousTimeConstant) {
  // After τ/dt steps a step input has reached 1 − 1/e.
  const double a = exponential_gain(2.0, 0.01);
  double y = 0.0;
  for (int i = 0; i < 200; ++i)
    y += a * (1.0 - y);
  EXPECT_NEAR(y, 1.0 - std::exp(-1.0), 1e-12);
  EXPECT_EQ(exponential_gain(0.0, 0.01), 1.0);
}

RestCoefficients rest_coefficients() {
  RestCoefficients c;
  c.alpha = exponential_gain(0.5, 0.01);
  c.gyro_dev_sq = std::pow(2.0 * std::numbers::pi / 180.0, 2);
  c.accel_dev_sq = 0.25;
  c.gyro_lp_max_sq = 3.0 * std::pow(4.0 * std::numbers::pi / 180.0, 2);
  c.min_duration_s = 1.5;
  return c;
}

TEST(RestDetector, DeclaresRestOnlyAfterTheMinimumTime) {
  const auto c = rest_coefficients();
  RestDetector r;
  int first_rest = -1;
  for (int i = 0; i < 300; ++i) {
    if (r.update(c, {0.001, 0.0, 0.0}, {0.0, 0.0, 9.81}, 0.01) && first_rest < 0) first_rest = i;
  }
  // The first sample only seeds the low-passes; 150 more reach 1.5 s.
  EXPECT_EQ(first_rest, 150);
}

TEST(RestDetector, ShakingIsNotRest) {
  const auto c = rest_coefficients();
  RestDetector r;
  for (int i = 0; i < 500; ++i) {
    const double shake = (i % 2) ? 1.0 : -1.0;
    EXPECT_FALSE(r.update(c, {0.0, 0.0, 0.0}, {shake, 0.0, 9.81}, 0.01));
  }
}

TEST(RestDetector, SteadyTurnAboutTheVerticalIsNotRest) {
  // Constant gyro and constant accelerometer, but 30 deg/s: not a bias.
  const auto c = rest_coefficients();
  RestDetector r;
  for (int i = 0; i < 500; ++i)
    EXPECT_FALSE(r.update(c, {0.0, 0.0, 0.52}, {0.0, 0.0, 9.81}, 0.01));
}

}  // namespace
}  // namespace quatd::fusion
