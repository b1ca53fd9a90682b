// SPDX-License-Identifier: MIT
// Online magnetometer calibration against exact truth: a simulated tumbling sensor whose
// magnetometer carries a known hard iron, soft iron and lag behind the gyro.
#include "quatd/fusion/mag_calibrator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <numbers>
#include <optional>
#include <vector>

#include "imu_synth.hpp"
#include "quatd/fusion/error_metrics.hpp"
#include "quatd/fusion/filter.hpp"

namespace quatd::fusion {
namespace {

using testing::ImuSynth;
using testing::kEarthField;

// m = A h + b: A symmetric (the soft iron a calibration undoes with T ∝ A⁻¹), b in µT.
const Mat3 kSoftIron =
    Mat3::from_rows({1.08, 0.04, -0.03}, {0.04, 0.93, 0.05}, {-0.03, 0.05, 1.02});
const Vec3 kHardIron{18.0, -11.0, 25.0};
constexpr double kCalDeg = std::numbers::pi / 180.0;

Vec3 tumble(double t) {
  return 1.5 * Vec3{std::sin(0.7 * t), std::cos(0.5 * t), std::sin(0.3 * t + 1.0)};
}

// Feeds `seconds` of tumbling to `sink(sample, truth rate)`, the magnetometer distorted by A, b
// and showing the field of `lag` samples earlier.
template <class Sink>
void run_tumble(ImuSynth& synth, double seconds, const Mat3& a, const Vec3& b, int lag,
                Sink&& sink) {
  std::deque<Vec3> fields;
  const int n = static_cast<int>(seconds / (static_cast<double>(synth.period_ns()) * 1e-9));
  for (int i = 0; i < n; ++i) {
    const Vec3 w = tumble(static_cast<double>(i) * 0.005);
    auto s = synth.step(w);
    fields.push_back(*s.imu.mag);
    if (static_cast<int>(fields.size()) > lag + 1) fields.pop_front();
    s.imu.mag = a * fields.front() + b;
    sink(s, w);
  }
}

double relative_error_to_identity(const Mat3& t, const Mat3& a) {
  // T A is the identity up to the scale the estimator cannot see.
  const Mat3 p = t * a;
  const double scale = trace(p) / 3.0;
  double worst = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      worst = std::max(worst, std::fabs(p(i, j) / scale - (i == j ? 1.0 : 0.0)));
  return worst;
}

void expect_near_hard_iron(const Vec3& b, double tolerance_ut) {
  EXPECT_NEAR(b.x, kHardIron.x, tolerance_ut);
  EXPECT_NEAR(b.y, kHardIron.y, tolerance_ut);
  EXPECT_NEAR(b.z, kHardIron.z, tolerance_ut);
}

MagCalCoefficients coefficients() {
  Params p;
  p.mag_calibration = true;
  return make_coefficients(p, 0.005).mag_cal;
}

TEST(MagCalibrator, RecoversHardIronSoftIronAndLagFromTheMotion) {
  const MagCalCoefficients c = coefficients();
  ASSERT_TRUE(c.enabled);
  MagCalibrator cal;
  ImuSynth synth(Quaternion{});
  run_tumble(synth, 60.0, kSoftIron, kHardIron, 2, [&](const testing::SynthSample& s, Vec3 w) {
    cal.update(c, *s.imu.mag, w, s.truth, s.imu.t_ns);
  });
  EXPECT_GT(cal.pairs, 100u);
  const Vec3 b = cal.hard_iron();
  expect_near_hard_iron(b, 0.2);
  EXPECT_LT(relative_error_to_identity(cal.correction, kSoftIron), 0.005);
  // Two samples at 200 Hz.
  EXPECT_NEAR(cal.lag_s, 0.010, 0.001);
}

TEST(MagCalibrator, LeavesACalibratedSensorAlone) {
  const MagCalCoefficients c = coefficients();
  MagCalibrator cal;
  ImuSynth synth(Quaternion{});
  run_tumble(synth, 60.0, Mat3::identity(), {}, 0, [&](const testing::SynthSample& s, Vec3 w) {
    cal.update(c, *s.imu.mag, w, s.truth, s.imu.t_ns);
  });
  EXPECT_GT(cal.pairs, 100u);
  EXPECT_LT(norm(cal.hard_iron()), 0.05);
  EXPECT_LT(relative_error_to_identity(cal.correction, Mat3::identity()), 1e-3);
  EXPECT_LT(std::fabs(cal.lag_s), 2e-4);
}

TEST(MagCalibrator, LearnsNothingWithoutRotation) {
  const MagCalCoefficients c = coefficients();
  MagCalibrator cal;
  ImuSynth synth(Quaternion{});
  for (int i = 0; i < 4000; ++i) {
    const auto s = synth.step({});
    EXPECT_FALSE(cal.update(c, kSoftIron * *s.imu.mag + kHardIron, {}, s.truth, s.imu.t_ns));
  }
  EXPECT_EQ(cal.pairs, 0u);
  EXPECT_EQ(cal.correction, Mat3::identity());
  EXPECT_EQ(cal.offset, Vec3{});
}

TEST(MagCalibrator, ADisturbanceDoesNotCarryTheEstimateAway) {
  const MagCalCoefficients c = coefficients();
  MagCalibrator cal;
  ImuSynth synth(Quaternion{});
  int i = 0;
  run_tumble(synth, 50.0, kSoftIron, kHardIron, 0, [&](testing::SynthSample s, Vec3 w) {
    // A magnet moved about near the sensor for the last 10 s: a field that changes in the earth
    // frame, so the pairs within it disagree with the rotation (a field merely different but fixed
    // in the earth frame would not: the pairs only ask for a constant field).
    const double t = static_cast<double>(i++) * 0.005;
    if (t > 40.0 && t < 50.0)
      *s.imu.mag += rotate(conjugate(s.truth),
                           50.0 * Vec3{std::cos(3.0 * t), std::sin(3.0 * t), 0.5 * std::sin(t)});
    cal.update(c, *s.imu.mag, w, s.truth, s.imu.t_ns);
  });
  const Vec3 b = cal.hard_iron();
  expect_near_hard_iron(b, 0.3);
}

// Feeds `cal` `seconds` of tumbling with the distortion kSoftIron, kHardIron and no lag.
void tumble_into(MagCalibrator& cal, ImuSynth& synth, double seconds) {
  const MagCalCoefficients c = coefficients();
  run_tumble(synth, seconds, kSoftIron, kHardIron, 0, [&](const testing::SynthSample& s, Vec3 w) {
    cal.update(c, *s.imu.mag, w, s.truth, s.imu.t_ns);
  });
}

TEST(MagCalibrator, FollowsABodyRotation) {
  MagCalibrator cal;
  ImuSynth synth(Quaternion{});
  tumble_into(cal, synth, 30.0);
  MagCalibrator turned = cal;
  const Quaternion r = from_axis_angle({0.3, -0.5, 0.8}, 1.1);
  turned.rotate_body(r);
  // A body vector's old coordinates are R · new.
  for (const Vec3 m : {Vec3{10, 20, -30}, Vec3{-40, 5, 12}, Vec3{0, 0, 50}}) {
    const Vec3 m_new = rotate(conjugate(r), m);
    const Vec3 expect = rotate(conjugate(r), cal.apply(m, {}));
    const Vec3 got = turned.apply(m_new, {});
    EXPECT_NEAR(got.x, expect.x, 1e-9);
    EXPECT_NEAR(got.y, expect.y, 1e-9);
    EXPECT_NEAR(got.z, expect.z, 1e-9);
  }
}

TEST(MagCalibrator, OnceAppliedSolvesAtMostEverySolveInterval) {
  for (const std::int64_t interval_ns : {std::int64_t{0}, std::int64_t{2'000'000'000}}) {
    MagCalCoefficients c = coefficients();
    c.solve_interval_ns = interval_ns;
    MagCalibrator cal;
    ImuSynth synth(Quaternion{});
    std::vector<std::int64_t> changes;  // instants the estimate moved, once applied
    run_tumble(synth, 60.0, kSoftIron, kHardIron, 0, [&](const testing::SynthSample& s, Vec3 w) {
      const auto before = cal.theta;
      const bool was_applied = cal.applied;
      cal.update(c, *s.imu.mag, w, s.truth, s.imu.t_ns);
      if (was_applied && cal.theta != before) changes.push_back(s.imu.t_ns);
    });
    ASSERT_TRUE(cal.applied) << interval_ns;
    ASSERT_GT(changes.size(), 5u) << interval_ns;
    std::int64_t shortest = std::numeric_limits<std::int64_t>::max();
    for (std::size_t i = 1; i < changes.size(); ++i)
      shortest = std::min(shortest, changes[i] - changes[i - 1]);
    if (interval_ns == 0)
      EXPECT_LT(shortest, 1'000'000'000) << "every pair is solved";
    else
      EXPECT_GE(shortest, interval_ns);
    // Solving less often still finds the calibration.
    const Vec3 b = cal.hard_iron();
    SCOPED_TRACE(interval_ns);
    expect_near_hard_iron(b, 0.3);
  }
}

// When the estimate is first applied, with a small and with a large hard iron.
double seconds_to_first_apply(const Vec3& hard_iron) {
  const MagCalCoefficients c = coefficients();
  MagCalibrator cal;
  ImuSynth synth(Quaternion{});
  double first = -1.0;
  run_tumble(synth, 60.0, kSoftIron, hard_iron, 0, [&](const testing::SynthSample& s, Vec3 w) {
    cal.update(c, *s.imu.mag, w, s.truth, s.imu.t_ns);
    if (cal.applied && first < 0.0) first = static_cast<double>(s.imu.t_ns) * 1e-9;
  });
  return first;
}

TEST(MagCalibrator, ALargeHardIronIsAppliedAsSoonAsASmallOne) {
  // The estimate's variance is widened by the residuals at the solution, not by those the first
  // pairs met while the estimate was still far off: those grow with the hard iron, and would
  // delay the calibration most where it is needed most.
  const double small = seconds_to_first_apply(0.1 * kHardIron);
  const double large = seconds_to_first_apply(2.0 * kHardIron);
  ASSERT_GT(small, 0.0);
  ASSERT_GT(large, 0.0);
  EXPECT_LT(large, 1.25 * small) << "small " << small << " s, large " << large << " s";
}

TEST(MagCalibrator, ScaledInformationIsTheSameInformation) {
  // The sums are kept times 1 / forget^n and brought back to scale before they overflow: a
  // calibrator whose sums are stored at a scale of 1e99 (so that they are rescaled within the
  // next pairs) must go on exactly as one stored at scale 1.
  const MagCalCoefficients c = coefficients();
  MagCalibrator cal;
  ImuSynth synth(Quaternion{});
  tumble_into(cal, synth, 20.0);
  MagCalibrator scaled = cal;
  cal.rescale_info();
  scaled.rescale_info();
  scaled.info_scale = 1e99;
  for (auto& v : scaled.info)
    v *= 1e99;
  for (auto& v : scaled.rhs)
    v *= 1e99;
  run_tumble(synth, 20.0, kSoftIron, kHardIron, 0, [&](const testing::SynthSample& s, Vec3 w) {
    cal.update(c, *s.imu.mag, w, s.truth, s.imu.t_ns);
    scaled.update(c, *s.imu.mag, w, s.truth, s.imu.t_ns);
  });
  EXPECT_LT(scaled.info_scale, 1e99) << "the sums were brought back to scale";
  cal.rescale_info();
  scaled.rescale_info();
  for (std::size_t i = 0; i < cal.info.size(); ++i)
    EXPECT_NEAR(scaled.info[i], cal.info[i], 1e-9 * std::fabs(cal.info[i]) + 1e-12) << i;
  for (std::size_t i = 0; i < cal.theta.size(); ++i)
    EXPECT_NEAR(scaled.theta[i], cal.theta[i], 1e-9) << i;
}

// Through the filter: the heading of an uncalibrated sensor, at rest after a minute of
// tumbling, is right with the online calibration and wrong without it.
double final_heading_error_deg(bool online) {
  Params p;
  p.mag_calibration = online;
  Filter f(p);
  ImuSynth synth(Quaternion{});
  synth.gyro_bias = {0.004, -0.003, 0.002};
  f.update(synth.first().imu);
  run_tumble(synth, 60.0, kSoftIron, kHardIron, 0,
             [&](const testing::SynthSample& s, Vec3) { f.update(s.imu); });
  for (int i = 0; i < 6000; ++i) {
    auto s = synth.step({});
    s.imu.mag = kSoftIron * *s.imu.mag + kHardIron;
    f.update(s.imu);
  }
  if (online) {
    const Vec3 b = f.state().mag_cal.hard_iron();
    expect_near_hard_iron(b, 0.5);
  }
  const OrientationError e = orientation_error(f.orientation(), synth.truth());
  return e.heading_rad * 180.0 / std::numbers::pi;
}

TEST(FilterMagCalibration, AnUncalibratedMagnetometerGivesTheRightHeading) {
  EXPECT_LT(final_heading_error_deg(true), 1.0);
  EXPECT_GT(final_heading_error_deg(false), 5.0);
}

TEST(FilterMagCalibration, TheHeadingBoundKnowsWhatIsNotLearnedYet) {
  Params p;
  p.mag_calibration = true;
  Filter f(p);
  ImuSynth synth(Quaternion{});
  f.update(synth.first().imu);
  double early_error = -1.0, early_bound = -1.0;
  int i = 0;
  run_tumble(synth, 60.0, kSoftIron, kHardIron, 0, [&](const testing::SynthSample& s, Vec3) {
    f.update(s.imu);
    if (++i == 400) {  // 2 s into the motion: the hard iron is not known yet
      early_error = orientation_error(f.orientation(), s.truth).heading_rad;
      early_bound = f.uncertainty().head95_rad();
    }
  });
  ASSERT_FALSE(f.state().mag_cal.applied && i < 400);
  EXPECT_GT(early_error, 5.0 * kCalDeg);
  EXPECT_GT(early_bound, early_error);
  // Learned, and 30 s of the calibrated field since: the bound has come down to what the
  // estimate knows, and still holds.
  for (int k = 0; k < 6000; ++k) {
    auto s = synth.step({});
    s.imu.mag = kSoftIron * *s.imu.mag + kHardIron;
    f.update(s.imu);
  }
  const double error = orientation_error(f.orientation(), synth.truth()).heading_rad;
  const double bound = f.uncertainty().head95_rad();
  EXPECT_TRUE(f.state().mag_cal.applied);
  EXPECT_LT(bound, 0.2 * early_bound);
  EXPECT_GT(bound, error) << "bound " << bound << ", early " << early_bound;
  EXPECT_LT(bound, 5.0 * kCalDeg) << "bound " << bound << ", early " << early_bound;
}

// The heading error 10 s after a start at rest with the uncalibrated magnetometer, from a
// saved calibration or from nothing.
double heading_error_after_restart_deg(const std::optional<MagCalSnapshot>& saved) {
  Params p;
  p.mag_calibration = true;
  Filter f(p);
  if (saved) f.set_mag_calibration(*saved);
  ImuSynth synth(from_axis_angle({0.2, 0.1, 1.0}, 2.0));
  for (int k = 0; k < 2000; ++k) {
    auto s = k == 0 ? synth.first() : synth.step({});
    s.imu.mag = kSoftIron * *s.imu.mag + kHardIron;
    f.update(s.imu);
  }
  return orientation_error(f.orientation(), synth.truth()).heading_rad / kCalDeg;
}

TEST(FilterMagCalibration, ASavedCalibrationIsInForceFromTheStart) {
  Params p;
  p.mag_calibration = true;
  Filter learner(p);
  EXPECT_FALSE(learner.mag_calibration()) << "nothing applied yet";
  ImuSynth synth(Quaternion{});
  learner.update(synth.first().imu);
  run_tumble(synth, 60.0, kSoftIron, kHardIron, 0,
             [&](const testing::SynthSample& s, Vec3) { learner.update(s.imu); });
  const auto saved = learner.mag_calibration();
  ASSERT_TRUE(saved);
  EXPECT_GT(saved->offset_var, 0.0);
  // A new filter given it applies it as it was, and learns on from it.
  Filter restarted(p);
  restarted.set_mag_calibration(*saved);
  EXPECT_EQ(restarted.mag_calibration(), saved);
  expect_near_hard_iron(restarted.state().mag_cal.hard_iron(), 0.5);
  EXPECT_LT(heading_error_after_restart_deg(saved), 1.0);
  EXPECT_GT(heading_error_after_restart_deg(std::nullopt), 5.0);
}

TEST(FilterMagCalibration, OffByDefaultAndIn6D) {
  for (const bool use_mag : {false, true}) {
    Params p;
    p.use_mag = use_mag;
    // Asked for in 6D, it has nothing to learn from; in 9D it is off unless asked for.
    if (!use_mag) p.mag_calibration = true;
    Filter f(p);
    ImuSynth synth(Quaternion{});
    f.update(synth.first().imu);
    run_tumble(synth, 20.0, kSoftIron, kHardIron, 0,
               [&](const testing::SynthSample& s, Vec3) { f.update(s.imu); });
    EXPECT_EQ(f.state().mag_cal.pairs, 0u) << use_mag;
    EXPECT_EQ(f.state().mag_cal.offset, Vec3{}) << use_mag;
  }
}

}  // namespace
}  // namespace quatd::fusion
