// SPDX-License-Identifier: MIT
#include <cmath>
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

TEST(Pipeline, ANewSegmentStartsTheFilterOverWithTheHeadingKept) {
  fusion::Params six;
  six.use_mag = false;
  Pipeline p({}, six);
  drivers::Sample s;
  s.accel = {0, 0, 9.81};
  s.gyro = {0, 0, 0.5};  // turning about the vertical
  for (int i = 0; i < 400; ++i) {
    s.t_ns = 1'000'000'000 + i * 5'000'000LL;
    p.process(s);
  }
  const double yaw = fusion::to_euler(p.last()->q).yaw;
  ASSERT_GT(std::abs(yaw), 0.5);
  // A replay's next pass begins: a different tilt, the same time line.
  s.t_ns += 5'000'000;
  s.gyro = {};
  s.accel = {0, 9.81 * std::sin(0.3), 9.81 * std::cos(0.3)};
  s.flags = drivers::kSampleNewSegment;
  const auto& snap = p.process(s);
  EXPECT_EQ(p.filter().diagnostics().reinitialisations, 1u);
  EXPECT_NEAR(fusion::to_euler(snap.q).yaw, yaw, 1e-9);
  EXPECT_NEAR(fusion::to_euler(snap.q).roll, 0.3, 1e-9);
}

TEST(Pipeline, AMountingChangeOnReloadAppliesWithoutATransient) {
  Pipeline p({}, {});
  drivers::Sample s;
  const fusion::Vec3 accel{0, 0, 9.81}, mag{0, 19, -45};
  for (int i = 0; i < 4000; ++i) {
    s.t_ns = 1'000'000'000 + i * 5'000'000LL;
    s.accel = accel;
    s.mag = mag;
    p.process(s);
  }
  const fusion::Quaternion before = p.last()->q;
  // The sensor is now declared mounted turned 90° about x: the same samples, another body.
  Calibration c;
  c.mounting = fusion::from_axis_angle({1, 0, 0}, std::numbers::pi / 2);
  p.reconfigure(c, {});
  s.t_ns += 5'000'000;
  const fusion::Quaternion after = p.process(s).q;
  // Body → earth is now (sensor → earth) ⊗ (body → sensor) at once, not seconds later.
  EXPECT_LT(fusion::angle_between(after, before * fusion::conjugate(c.mounting)), 1e-3);
}

}  // namespace
}  // namespace quatd::daemon
