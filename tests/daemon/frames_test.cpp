// SPDX-License-Identifier: MIT
// Output frames: checked against the axis definitions with known vectors, not against the
// implementation's own constants.
#include <random>

#include <gtest/gtest.h>

#include "quatd/daemon/frames.hpp"
#include "quatd/fusion/quaternion.hpp"

namespace quatd::daemon {
namespace {

using fusion::Quaternion;
using fusion::Vec3;

// The definitions: NED = (north, east, down), NWU = (north, west, up) of an ENU vector.
Vec3 enu_to_ned(const Vec3& v) {
  return {v.y, v.x, -v.z};
}
Vec3 enu_to_nwu(const Vec3& v) {
  return {v.y, -v.x, v.z};
}

void expect_near(const Vec3& a, const Vec3& b) {
  EXPECT_NEAR(a.x, b.x, 1e-12);
  EXPECT_NEAR(a.y, b.y, 1e-12);
  EXPECT_NEAR(a.z, b.z, 1e-12);
}

TEST(EarthFrames, FixedRotationsMapTheAxesAsDefined) {
  // East, north, up in ENU are x, y, z; in NED they are y, x, −z; in NWU −y, x, z.
  const Quaternion ned = enu_to(EarthFrame::kNed);
  expect_near(fusion::rotate(ned, {1, 0, 0}), {0, 1, 0});
  expect_near(fusion::rotate(ned, {0, 1, 0}), {1, 0, 0});
  expect_near(fusion::rotate(ned, {0, 0, 1}), {0, 0, -1});
  const Quaternion nwu = enu_to(EarthFrame::kNwu);
  expect_near(fusion::rotate(nwu, {1, 0, 0}), {0, -1, 0});
  expect_near(fusion::rotate(nwu, {0, 1, 0}), {1, 0, 0});
  expect_near(fusion::rotate(nwu, {0, 0, 1}), {0, 0, 1});
  EXPECT_EQ(enu_to(EarthFrame::kEnu), Quaternion::identity());
}

TEST(EarthFrames, OrientationInAFrameRotatesSensorVectorsIntoThatFrame) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n;
  for (int i = 0; i < 1000; ++i) {
    const Quaternion q = fusion::normalized({n(rng), n(rng), n(rng), n(rng)});
    const Vec3 v{n(rng), n(rng), n(rng)};
    const Vec3 v_enu = fusion::rotate(q, v);
    expect_near(fusion::rotate(orientation_in(EarthFrame::kNed, q), v), enu_to_ned(v_enu));
    expect_near(fusion::rotate(orientation_in(EarthFrame::kNwu, q), v), enu_to_nwu(v_enu));
    expect_near(fusion::rotate(orientation_in(EarthFrame::kEnu, q), v), v_enu);
  }
}

TEST(EarthFrames, LevelSensorFacingNorthHasTheExpectedNedYaw) {
  // Sensor x pointing north, z up (ENU yaw +90°). In NED the sensor's z points down-negative,
  // so a sensor with x north and z down (the aerospace body) would have yaw 0: check that the
  // sensor x axis comes out as NED north.
  const Quaternion q = fusion::from_axis_angle({0, 0, 1}, std::numbers::pi / 2);
  expect_near(fusion::rotate(orientation_in(EarthFrame::kNed, q), {1, 0, 0}), {1, 0, 0});
  expect_near(fusion::rotate(orientation_in(EarthFrame::kNwu, q), {1, 0, 0}), {1, 0, 0});
}

TEST(EarthFrames, NamesParseInAnyCase) {
  EXPECT_EQ(parse_earth_frame("ned"), EarthFrame::kNed);
  EXPECT_EQ(parse_earth_frame("NWU"), EarthFrame::kNwu);
  EXPECT_EQ(parse_earth_frame("Enu"), EarthFrame::kEnu);
  EXPECT_FALSE(parse_earth_frame("NEU"));
  EXPECT_EQ(to_string(EarthFrame::kNed), "NED");
}

}  // namespace
}  // namespace quatd::daemon
