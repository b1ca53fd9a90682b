// SPDX-License-Identifier: MIT
// The filter's uncertainty (docs/uncertainty.md): the quantiles and the channel algebra
// against closed forms and Monte Carlo, coverage against the exact truth of simulated logs at
// several noise levels, the unobservable 6D heading, rejected samples and disturbed fields, and
// coverage on the bundled BROAD excerpt.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <string>
#include <utility>

#include "imu_synth.hpp"
#include "quatd/fusion/error_metrics.hpp"
#include "quatd/fusion/filter.hpp"
#include "quatd/fusion/uncertainty.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"
#include "quatd/sim/generator.hpp"

namespace quatd::fusion {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

TEST(Uncertainty, BoundsAreTheRayleighAndNormalQuantiles) {
  const Uncertainty u{0.01, 0.04};
  const double incl = u.incl95_rad() / 0.1;
  const double head = u.head95_rad() / 0.2;
  // Rayleigh CDF 1 − exp(−x²/2) and the normal's two-sided 1 − erfc(x/√2) are 0.95 there.
  EXPECT_NEAR(1.0 - std::exp(-0.5 * incl * incl), 0.95, 1e-12);
  EXPECT_NEAR(1.0 - std::erfc(head / std::sqrt(2.0)), 0.95, 1e-12);
}

TEST(Uncertainty, CovarianceIsDiagonalTiltTiltHeadingRowMajor) {
  const auto c = Uncertainty{0.01, 0.04}.covariance_enu();
  const std::array<double, 9> want{0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.04};
  EXPECT_EQ(c, want);
}

TEST(Uncertainty, NonFiniteOrNegativeVariancesGiveFiniteBounds) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Uncertainty u : {Uncertainty{nan, nan}, Uncertainty{inf, inf}, Uncertainty{-1, -1}}) {
    EXPECT_TRUE(std::isfinite(u.incl95_rad()));
    EXPECT_TRUE(std::isfinite(u.head95_rad()));
    for (const double v : u.covariance_enu())
      EXPECT_TRUE(std::isfinite(v));
  }
  EXPECT_EQ((Uncertainty{-1, -1}.head95_rad()), 0.0);
  EXPECT_EQ((Uncertainty{nan, inf}.covariance_enu()[8]), kHeadingVarianceCap);
}

// The channel against a Monte Carlo of the model it claims: angle and bias errors driven by
// white rate noise and a bias walk, corrected with fixed gains toward noisy measurements.
TEST(ErrorChannel, MatchesAMonteCarloOfItsOwnModel) {
  const double dt = 0.01, q_rate = 4e-6, q_bias = 1e-8, k = 0.02, kb = 0.002, r = 1e-4;
  ErrorChannel c{1e-4, 0.0, 1e-6};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  constexpr int kRuns = 20000;
  std::vector<double> angle(kRuns), bias(kRuns);
  for (int i = 0; i < kRuns; ++i) {
    angle[i] = 1e-2 * n01(rng);
    bias[i] = 1e-3 * n01(rng);
  }
  for (int step = 0; step < 300; ++step) {
    c = c.propagated(dt, q_rate, q_bias);
    c.correct(k, kb, r);
    for (int i = 0; i < kRuns; ++i) {
      // Exact discretisation of angle' = bias + w, bias' = v over dt.
      const double wb = std::sqrt(q_bias * dt) * n01(rng);
      const double z1 = n01(rng), z2 = n01(rng);
      // The angle's share of the bias walk over the step, correlated with wb.
      const double wa = std::sqrt(q_rate * dt) * z1 + std::sqrt(q_bias * dt * dt * dt / 12.0) * z2 +
                        0.5 * dt * wb;
      angle[i] += bias[i] * dt + wa;
      bias[i] += wb;
      const double innovation = angle[i] - std::sqrt(r) * n01(rng);
      angle[i] -= k * innovation;
      bias[i] -= kb * innovation;
    }
  }
  double aa = 0, ab = 0, bb = 0;
  for (int i = 0; i < kRuns; ++i) {
    aa += angle[i] * angle[i];
    ab += angle[i] * bias[i];
    bb += bias[i] * bias[i];
  }
  // 20000 draws: a variance estimate is good to about 1 % (2/√N); 5 % is a safe margin.
  EXPECT_NEAR(aa / kRuns, c.angle_var, 0.05 * c.angle_var);
  EXPECT_NEAR(bb / kRuns, c.bias_var, 0.05 * c.bias_var);
  EXPECT_NEAR(ab / kRuns, c.cross, 0.1 * std::sqrt(c.angle_var * c.bias_var));
}

// A simulated sensor whose noise is exactly what the filter is told: white gyro and
// accelerometer (and magnetometer) noise, a gyro bias walk, and a constant gyro bias drawn from
// the filter's prior; no calibration residuals, exact time stamps.
struct SimCoverage {
  BoundCoverage incl, head;
};

Params matched_params(double level, bool use_mag) {
  Params p;
  p.use_mag = use_mag;
  p.gyro_noise_density = 0.008 * kDeg * level;
  p.gyro_random_walk = 0.002 * kDeg * level;
  p.accel_noise_density = 180e-6 * 9.81 * level;
  p.mag_noise_uT = 0.3 * level;
  p.gyro_bias_prior_deg_s = 0.3;
  p.accel_bias_residual_m_s2 = 0.0;
  p.mag_bias_residual_uT = 0.0;
  p.gyro_scale_error = 0.0;
  p.timestamp_uncertainty_s = 0.0;
  return p;
}

void simulate_coverage(double level, bool use_mag, std::uint64_t seed, SimCoverage& out) {
  const Params p = matched_params(level, use_mag);
  sim::SimConfig c;
  c.motion = sim::Motion::kStatic;
  c.rate_hz = 200.0;
  c.duration_s = 10.0;
  c.seed = seed;
  c.with_mag = use_mag;
  c.sensors = sim::SensorModel::ideal();
  c.sensors.gyro.noise_density = p.gyro_noise_density;
  c.sensors.gyro.bias_walk = p.gyro_random_walk;
  std::mt19937_64 rng(seed * 977);
  std::normal_distribution<double> bias(0.0, p.gyro_bias_prior_deg_s * kDeg);
  c.sensors.gyro.bias = {bias(rng), bias(rng), bias(rng)};
  c.sensors.accel.noise_density = p.accel_noise_density;
  // sim: per-sample σ = density · √rate; the filter's figure is per sample.
  c.sensors.mag.noise_density = p.mag_noise_uT / std::sqrt(c.rate_hz);
  // 10 s still (as a recording starts, and as BROAD's trials do: the bias is learned), then
  // 60 s of random rotation from the same attitude, scored.
  Filter f(p);
  std::int64_t t0 = 0;
  for (const bool moving : {false, true}) {
    sim::Generator g(c);
    while (const auto s = g.next()) {
      const auto& x = s->sample;
      std::optional<Vec3> mag;
      if (x.mag) mag = *x.mag;
      f.update({t0 + x.t_ns, x.gyro, x.accel, mag});
      // The rest detector lags the start of the motion, and takes part of the first turn for
      // bias, an error the uncertainty does not model (docs/uncertainty.md); the disturbance that
      // leaves in the tilt low-pass takes another τ_acc or two to fade: scored from 20 s on.
      if (!moving || x.t_ns < 20'000'000'000) continue;
      const OrientationError e = orientation_error(f.orientation(), s->truth);
      const Uncertainty u = f.uncertainty();
      out.incl.add(e.inclination_rad, u.incl95_rad());
      if (use_mag) out.head.add(e.heading_rad, u.head95_rad());
    }
    t0 += 10'000'000'000 + 5'000'000;
    c.motion = sim::Motion::kRandom;
    c.motion_params.rms_dps = 60.0;
    c.duration_s = 60.0;
  }
}

class SimulatedCoverage : public ::testing::TestWithParam<double> {};

// Over many seeds (the errors of one run are correlated over the filter's seconds-long time
// constants, so one run holds only a few independent samples), at least 90 % of the samples are
// within their bounds, and the bounds are not loose. The model is conservative here (nearly all
// samples within; docs/uncertainty.md): it takes the bias error as fixed in the earth frame,
// while the rotating sensor turns it about and averages part of its drift away. The sharpness
// bounds sit above what was measured (tilt 2.37–2.47 ×, heading 3.4–5.2 × the RMSE; the
// target for real data is 2.5 ×).
TEST_P(SimulatedCoverage, NinetyFivePercentBoundsHoldAgainstExactTruth) {
  SimCoverage six, nine;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    simulate_coverage(GetParam(), false, seed, six);
    simulate_coverage(GetParam(), true, seed, nine);
  }
  RecordProperty("incl_within", std::to_string(six.incl.fraction_within()));
  RecordProperty("incl_bound_over_rmse",
                 std::to_string(six.incl.mean_bound() / six.incl.rms_error()));
  RecordProperty("head_within", std::to_string(nine.head.fraction_within()));
  RecordProperty("head_bound_over_rmse",
                 std::to_string(nine.head.mean_bound() / nine.head.rms_error()));
  EXPECT_GT(six.incl.fraction_within(), 0.90);
  EXPECT_LT(six.incl.mean_bound(), 2.75 * six.incl.rms_error());
  EXPECT_GT(nine.head.fraction_within(), 0.90);
  EXPECT_LT(nine.head.mean_bound(), 6.0 * nine.head.rms_error());
}

INSTANTIATE_TEST_SUITE_P(NoiseLevels, SimulatedCoverage, ::testing::Values(1.0, 4.0, 16.0));

ImuSample still_sample(std::int64_t t_ns, bool with_mag, double mag_scale = 1.0) {
  ImuSample s{t_ns, {0.0, 0.0, 0.0}, {0.0, 0.0, 9.81}, std::nullopt};
  if (with_mag) s.mag = Vec3{0.0, 20.0 * mag_scale, -45.0 * mag_scale};
  return s;
}

TEST(FilterUncertainty, SixDHeadingGrowsWithoutLimit) {
  Params p;
  p.use_mag = false;
  Filter f(p);
  const std::int64_t step = 10'000'000;  // 100 Hz
  std::int64_t t = 0;
  std::array<double, 3> h{};
  const std::array<int, 3> minutes{1, 10, 60};
  for (std::size_t i = 0; i < 3; ++i) {
    for (; t < minutes[i] * 60'000'000'000LL; t += step)
      f.update(still_sample(t, false));
    h[i] = f.uncertainty().heading_var_rad2;
  }
  // A random walk: the variance keeps growing at (at least) the same rate, it never levels
  // off (even at rest, where the bias is learned best).
  const double early_rate = (h[1] - h[0]) / 9.0;
  const double late_rate = (h[2] - h[1]) / 50.0;
  EXPECT_GT(early_rate, 0.0);
  EXPECT_GT(late_rate, 0.9 * early_rate);
  // The tilt, observed, stays bounded.
  EXPECT_LT(f.uncertainty().incl95_rad(), 1.0 * kDeg);
}

TEST(FilterUncertainty, NineDHeadingIsBoundedByTheMagnetometer) {
  Filter f;
  const std::int64_t step = 10'000'000;
  for (std::int64_t t = 0; t < 600'000'000'000LL; t += step)
    f.update(still_sample(t, true));
  EXPECT_LT(f.uncertainty().head95_rad(), 5.0 * kDeg);
}

TEST(FilterUncertainty, RejectedSamplesDoNotShrinkIt) {
  Filter f;
  const std::int64_t step = 10'000'000;
  std::int64_t t = 0;
  for (; t < 20'000'000'000LL; t += step)
    f.update(still_sample(t, true));
  const Uncertainty before = f.uncertainty();
  // 0.4 s (less than max_gap_s) of samples the filter must reject.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 40; ++i, t += step) {
    ImuSample s = still_sample(t, true);
    s.accel.x = nan;
    f.update(s);
  }
  ASSERT_EQ(f.diagnostics().rejected_samples, 40u);
  f.update(still_sample(t, true));
  const Uncertainty after = f.uncertainty();
  EXPECT_GT(after.tilt_var_rad2, before.tilt_var_rad2);
  EXPECT_GT(after.heading_var_rad2, before.heading_var_rad2);
}

TEST(FilterUncertainty, ADisturbedFieldLetsTheHeadingBoundGrow) {
  Filter f;
  const std::int64_t step = 10'000'000;
  std::int64_t t = 0;
  for (; t < 60'000'000'000LL; t += step)
    f.update(still_sample(t, true));
  const double before = f.uncertainty().heading_var_rad2;
  // A field 50 % stronger (a magnet nearby) is rejected for 15 s (a new one is adopted only
  // after 20 s of consistent motion): the heading runs on the gyro and its variance grows.
  double last = before;
  for (; t < 75'000'000'000LL; t += step) {
    f.update(still_sample(t, true, 1.5));
    const double h = f.uncertainty().heading_var_rad2;
    ASSERT_GE(h, last) << "t = " << static_cast<double>(t) * 1e-9;
    last = h;
  }
  EXPECT_TRUE(f.diagnostics().mag_rejected);
  EXPECT_GT(last, before);
}

// A steady turn about the vertical with a magnetometer that shows the field of `lag_samples`
// samples earlier: the heading follows the lagging field, τ ω behind the truth. Returns the
// final heading error and the filter's 95 % heading bound, rad.
std::pair<double, double> steady_turn_with_lagged_mag(double lag_uncertainty_s, int lag_samples) {
  Params p;
  p.mag_lag_uncertainty_s = lag_uncertainty_s;
  Filter f(p);
  testing::ImuSynth synth(Quaternion{});
  f.update(synth.first().imu);
  std::deque<Vec3> fields;
  const Vec3 turn{0.0, 0.0, 1.0};  // rad/s, about the vertical
  // 30 s at rest (the bias is learned: its prior alone would make the bound far wider than
  // the lag's error), then 60 s of turning, at 200 Hz.
  for (int i = 0; i < 18000; ++i) {
    auto s = synth.step(i < 6000 ? Vec3{} : turn);
    fields.push_back(*s.imu.mag);
    if (static_cast<int>(fields.size()) > lag_samples + 1) fields.pop_front();
    s.imu.mag = fields.front();
    f.update(s.imu);
  }
  const OrientationError e = orientation_error(f.orientation(), synth.truth());
  return {e.heading_rad, f.uncertainty().head95_rad()};
}

TEST(FilterUncertainty, AMagnetometerLagInASteadyTurnIsInTheHeadingBound) {
  // 8 samples at 200 Hz: 40 ms, at 1 rad/s a heading 2.3° behind.
  const auto [error, bound] = steady_turn_with_lagged_mag(0.04, 8);
  EXPECT_NEAR(error, 0.04, 0.005);
  EXPECT_GT(bound, error);
  // Without the lag in the model the bound is too tight for that error, and the lag's term is
  // what makes the difference: 1.96 σ_τ ω in quadrature. With no lag in the data the error is
  // gone.
  const auto [error_unmodelled, bound_unmodelled] = steady_turn_with_lagged_mag(0.0, 8);
  EXPECT_NEAR(error_unmodelled, error, 1e-9);
  EXPECT_LT(bound_unmodelled, error);
  EXPECT_NEAR(bound * bound - bound_unmodelled * bound_unmodelled, std::pow(1.96 * 0.04, 2),
              0.05 * std::pow(1.96 * 0.04, 2));
  EXPECT_LT(steady_turn_with_lagged_mag(0.04, 0).first, 0.002);
}

TEST(FilterUncertainty, OffComputesNothingAndLeavesTheEstimateAlone) {
  Params off;
  off.track_uncertainty = false;
  Filter a, b(off);
  sim::SimConfig c;
  c.rate_hz = 200.0;
  c.duration_s = 20.0;
  sim::Generator g(c);
  while (const auto s = g.next()) {
    std::optional<Vec3> mag;
    if (s->sample.mag) mag = *s->sample.mag;
    const ImuSample x{s->sample.t_ns, s->sample.gyro, s->sample.accel, mag};
    a.update(x);
    b.update(x);
    ASSERT_EQ(a.orientation(), b.orientation());
  }
  EXPECT_EQ(b.uncertainty().tilt_var_rad2, 0.0);
  EXPECT_GT(a.uncertainty().tilt_var_rad2, 0.0);
}

TEST(FilterUncertainty, ASavedStateContinuesWithTheSameUncertainty) {
  sim::SimConfig c;
  c.rate_hz = 200.0;
  c.duration_s = 20.0;
  sim::Generator g(c);
  Filter a, b;
  std::size_t n = 0;
  while (const auto s = g.next()) {
    std::optional<Vec3> mag;
    if (s->sample.mag) mag = *s->sample.mag;
    const ImuSample x{s->sample.t_ns, s->sample.gyro, s->sample.accel, mag};
    a.update(x);
    if (++n == 2001) b.restore(a.state());  // mid-window: pending time and rotation too
    if (n > 2001) {
      b.update(x);
      ASSERT_EQ(a.uncertainty().tilt_var_rad2, b.uncertainty().tilt_var_rad2);
      ASSERT_EQ(a.uncertainty().heading_var_rad2, b.uncertainty().heading_var_rad2);
    }
  }
}

// The bundled 30 s of BROAD trial 21 (CC BY 4.0, data/README.md): a real sensor, fast rotation
// and translation. The full trial gives 99.4 % within and a mean bound of 2.0 × the RMSE
// (docs/uncertainty.md); the excerpt's bounds leave room for small model changes.
TEST(BroadExcerptUncertainty, SixDInclinationBoundCoversTheTruth) {
  recording::Reader r(std::string(QUATD_SOURCE_DIR) + "/data/broad_21_fast_combined_30-60s.csv");
  const recording::ImuColumns cols(r.header(), r.path());
  Params p;
  p.use_mag = false;
  Filter f(p);
  BoundCoverage incl;
  while (const auto* row = r.next()) {
    const auto rec = cols.record(*row);
    f.update({recording::seconds_to_ns(rec.t_s), rec.gyro, rec.accel, rec.mag});
    if (rec.truth && rec.movement.value_or(false))
      incl.add(orientation_error(f.orientation(), *rec.truth).inclination_rad,
               f.uncertainty().incl95_rad());
  }
  ASSERT_GT(incl.count(), 5000u);
  RecordProperty("incl_within", std::to_string(incl.fraction_within()));
  RecordProperty("bound_over_rmse", std::to_string(incl.mean_bound() / incl.rms_error()));
  EXPECT_GT(incl.fraction_within(), 0.90);
  EXPECT_LT(incl.mean_bound(), 2.5 * incl.rms_error());
}

}  // namespace
}  // namespace quatd::fusion
