// SPDX-License-Identifier: MIT
#include "allan_deviation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "quatd/sim/generator.hpp"

namespace quatd::quatctl {
namespace {

TEST(AllanDeviation, OfALinearRampIsRateTimesTauOverRootTwo) {
  // Adjacent cluster means of x = r·t differ by exactly r·τ, so σ²(τ) = (r τ)² / 2 at every τ:
  // an analytic fact the overlapping estimator must reproduce to rounding.
  const double r = 0.25, tau0 = 0.01;
  std::vector<double> x(5000);
  for (std::size_t i = 0; i < x.size(); ++i)
    x[i] = 3.0 + r * tau0 * static_cast<double>(i);
  const auto curve = allan_deviation(x, tau0);
  ASSERT_GT(curve.size(), 20u);
  for (const AllanPoint& p : curve)
    EXPECT_NEAR(p.adev, r * p.tau_s / std::sqrt(2.0), 1e-9 * p.tau_s);
  EXPECT_LE(curve.back().tau_s, 2499 * tau0 + 1e-12);
}

TEST(AllanDeviation, OfAConstantIsZeroAndTooShortARecordHasNoCurve) {
  const std::vector<double> c(1000, 7.5);
  for (const AllanPoint& p : allan_deviation(c, 0.1))
    EXPECT_EQ(p.adev, 0.0);
  EXPECT_TRUE(allan_deviation(std::vector<double>{1.0, 2.0}, 0.1).empty());
  EXPECT_THROW(allan_deviation(c, 0.0), std::invalid_argument);
  const NoiseFit none = fit_noise(allan_deviation(c, 0.1));
  EXPECT_EQ(none.white, 0.0);
  EXPECT_EQ(none.random_walk, 0.0);
}

TEST(AllanDeviation, ClusterSizesAreSpacedEvenlyPerDecade) {
  std::vector<double> x(100001, 0.0);
  const auto curve = allan_deviation(x, 1.0, 10);
  // m = 1 … 50000: 4.7 decades at ten per decade, the smallest m rounded to distinct integers.
  ASSERT_GE(curve.size(), 40u);
  for (std::size_t i = 1; i < curve.size(); ++i) {
    EXPECT_GT(curve[i].tau_s, curve[i - 1].tau_s);
    if (curve[i].tau_s > 200.0) {
      EXPECT_NEAR(curve[i].tau_s / curve[i - 1].tau_s, 1.2589, 0.01);
    }
  }
}

TEST(AllanNoiseFit, RecoversTheModelsCoefficientsFromItsExactCurve) {
  // The fit is exact on a curve the model itself generates: every term, and every subset.
  for (const NoiseFit truth : {NoiseFit{2e-3, 4e-5, 3e-6}, NoiseFit{2e-3, 0.0, 0.0},
                               NoiseFit{0.0, 0.0, 1e-5}, NoiseFit{5e-4, 0.0, 2e-6}}) {
    std::vector<AllanPoint> curve;
    for (double tau = 0.01; tau < 5000.0; tau *= 1.2589)
      curve.push_back({tau, model_adev(truth, tau), 1e6 / tau});
    const NoiseFit fit = fit_noise(curve);
    EXPECT_NEAR(fit.white, truth.white, 1e-6 * truth.white + 1e-8);
    EXPECT_NEAR(fit.bias_instability, truth.bias_instability, 1e-6 * truth.bias_instability + 1e-8);
    EXPECT_NEAR(fit.random_walk, truth.random_walk, 1e-6 * truth.random_walk + 1e-8);
  }
}

// A still, noisy gyro and accelerometer from the simulator, whose noise model is known.
struct Recovered {
  NoiseFit gyro, accel;
};
Recovered simulate_and_fit(double gyro_n, double gyro_k, double accel_n, double accel_k,
                           double rate_hz, double duration_s, std::uint64_t seed) {
  sim::SimConfig c;
  c.motion = sim::Motion::kStatic;
  c.rate_hz = rate_hz;
  c.duration_s = duration_s;
  c.seed = seed;
  c.with_mag = false;
  c.sensors = sim::SensorModel::ideal();
  c.sensors.gyro.noise_density = gyro_n;
  c.sensors.gyro.bias_walk = gyro_k;
  c.sensors.accel.noise_density = accel_n;
  c.sensors.accel.bias_walk = accel_k;
  sim::Generator g(c);
  std::vector<double> gx, az;
  while (const auto s = g.next()) {
    gx.push_back(s->sample.gyro.x);
    az.push_back(s->sample.accel.z);
  }
  return {fit_noise(allan_deviation(gx, 1.0 / rate_hz)),
          fit_noise(allan_deviation(az, 1.0 / rate_hz))};
}

TEST(AllanNoiseFit, RecoversTheSimulatedNoiseDensityAndRandomWalkWithinTenPercent) {
  // Densities of a consumer MEMS part (0.01 °/s/√Hz, 200 µg/√Hz) and random walks that cross
  // the white noise at τ ≈ 30 s, in a record 1000 times longer.
  const double gn = 1.75e-4, gk = 1e-5, an = 2e-3, ak = 1.2e-4;
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    const Recovered r = simulate_and_fit(gn, gk, an, ak, 20.0, 30000.0, seed);
    EXPECT_NEAR(r.gyro.white, gn, 0.1 * gn) << "seed " << seed;
    EXPECT_NEAR(r.gyro.random_walk, gk, 0.1 * gk) << "seed " << seed;
    EXPECT_NEAR(r.accel.white, an, 0.1 * an) << "seed " << seed;
    EXPECT_NEAR(r.accel.random_walk, ak, 0.1 * ak) << "seed " << seed;
    // No bias instability in the simulated sensor: whatever floor the fit finds in the
    // statistical scatter is at most 5 % of the variance at the curve's minimum.
    const double floor = bias_instability_floor_factor() * r.gyro.bias_instability;
    EXPECT_LT(floor * floor, 0.05 * r.gyro.adev_min * r.gyro.adev_min) << "seed " << seed;
  }
}

TEST(AllanNoiseFit, WhiteNoiseAloneGivesNoRandomWalk) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  const double rate = 100.0, density = 3e-3;
  std::vector<double> x(400000);
  for (double& v : x)
    v = density * std::sqrt(rate) * n(rng);
  const NoiseFit fit = fit_noise(allan_deviation(x, 1.0 / rate));
  EXPECT_NEAR(fit.white, density, 0.03 * density);
  // What random walk the fit reads into the scatter of the longest τ (ten clusters, ±45 % in
  // σ²) stays under the white noise there: below half of it in deviation.
  EXPECT_LT(fit.random_walk * std::sqrt(fit.tau_max_s / 3.0),
            0.5 * density / std::sqrt(fit.tau_max_s));
}

}  // namespace
}  // namespace quatd::quatctl
