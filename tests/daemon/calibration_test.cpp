// SPDX-License-Identifier: MIT
#include <numbers>

#include <gtest/gtest.h>

#include "quatd/client/binary_frame.hpp"
#include "quatd/daemon/calibration.hpp"
#include "quatd/daemon/pipeline.hpp"

namespace quatd::daemon {
namespace {

TEST(Calibration, IdentityLeavesSamplesBitForBit) {
  drivers::Sample s;
  s.t_ns = 5;
  s.gyro = {0.1, 0.2, 0.3};
  s.accel = {1.0 / 3.0, 2.0, 9.0};
  s.mag = fusion::Vec3{1e-300, 2.0, 3.0};
  const Calibration c;
  EXPECT_TRUE(c.is_identity());
  const auto out = c.apply(s);
  EXPECT_EQ(out.gyro, s.gyro);
  EXPECT_EQ(out.accel, s.accel);
  EXPECT_EQ(out.mag, s.mag);
}

TEST(Calibration, CorrectionsThenMountingWithKnownVectors) {
  Calibration c;
  c.gyro_bias = {0.01, 0.0, 0.0};
  c.accel_offset = {0.0, 0.0, 1.0};
  c.accel_matrix = fusion::Mat3::diagonal({1.0, 1.0, 0.5});
  c.mag_hard_iron = {10.0, 0.0, 0.0};
  c.mag_soft_iron = fusion::Mat3::diagonal({2.0, 1.0, 1.0});
  // Sensor mounted rotated +90° about z: sensor x is body y.
  c.mounting = fusion::from_axis_angle({0, 0, 1}, std::numbers::pi / 2);
  drivers::Sample s;
  s.gyro = {0.11, 0.0, 0.0};
  s.accel = {0.0, 0.0, 21.0};
  s.mag = fusion::Vec3{15.0, 0.0, 0.0};
  const auto out = c.apply(s);
  EXPECT_NEAR(out.gyro.x, 0.0, 1e-12);
  EXPECT_NEAR(out.gyro.y, 0.1, 1e-12);    // (0.11 − 0.01) on sensor x → body y
  EXPECT_NEAR(out.accel.z, 10.0, 1e-12);  // 0.5 · (21 − 1)
  EXPECT_NEAR(out.mag->y, 10.0, 1e-12);   // 2 · (15 − 10) → body y
  EXPECT_NEAR(out.mag->x, 0.0, 1e-12);
}

TEST(Pipeline, SequenceNumbersCountFromZeroAndFlagsFollowTheFilter) {
  Pipeline p({}, {});
  drivers::Sample s;
  s.accel = {0, 0, 9.81};
  for (int i = 0; i < 3; ++i) {
    s.t_ns = (i + 1) * 10'000'000;
    const auto& snap = p.process(s);
    EXPECT_EQ(snap.seq, static_cast<std::uint64_t>(i));
    EXPECT_TRUE(snap.flags & client::kFlagInitializing);
    EXPECT_TRUE(snap.flags & client::kFlagNoMag);
  }
  // A sample whose time does not increase is rejected and flagged.
  EXPECT_TRUE(p.process(s).flags & client::kFlagRejected);
}

TEST(Pipeline, TareMakesTheCurrentOrientationTheIdentity) {
  Pipeline p({}, {});
  drivers::Sample s;
  s.accel = {0, 9.81, 0};  // tilted 90° about x
  s.t_ns = 1;
  const auto before = p.process(s).q;
  EXPECT_GT(fusion::angle_between(before, fusion::Quaternion::identity()), 1.0);
  p.tare();
  s.t_ns = 2;
  const auto after = p.process(s).q;
  EXPECT_LT(fusion::angle_between(after, fusion::Quaternion::identity()), 1e-6);
}

// The `aid` command's speed reaches the filter for kAidHoldNs of sample time and is then
// dropped; a source's own speed wins over it.
TEST(Pipeline, AidSpeedHoldsForABoundedTimeThenIsDropped) {
  Pipeline p({}, {});
  drivers::Sample s;
  s.accel = {0, 0, 9.81};
  const std::int64_t step = 10'000'000;  // 100 Hz
  s.t_ns = step;
  p.process(s);
  EXPECT_FALSE(p.filter().diagnostics().speed_aided);
  p.set_speed(12.5);
  EXPECT_EQ(p.aid_speed(), 12.5);
  std::int64_t t = s.t_ns;
  for (; t <= s.t_ns + Pipeline::kAidHoldNs; t += step) {
    drivers::Sample x = s;
    x.t_ns = t + step;
    p.process(x);
    ASSERT_TRUE(p.filter().diagnostics().speed_aided) << t;
  }
  drivers::Sample late = s;
  late.t_ns = t + 2 * step;
  p.process(late);
  EXPECT_FALSE(p.filter().diagnostics().speed_aided);
  EXPECT_FALSE(p.aid_speed());
  // A source's speed is used whatever the client said.
  p.set_speed(3.0);
  late.t_ns += step;
  late.speed_m_s = 7.0;
  p.process(late);
  EXPECT_TRUE(p.filter().diagnostics().speed_aided);
  EXPECT_EQ(p.filter().state().speed.speed_lp, 7.0);
}

}  // namespace
}  // namespace quatd::daemon
