// SPDX-License-Identifier: MIT
// A synthetic log through the path of `quatctl fuse` (Reader + Filter), scored against its
// own truth. The tilt bounds sit about twice above what the default filter measures, so an
// accuracy regression fails them, as does a broken convention anywhere (a frame, a sign, a
// time base). Heading bounds stay loose: the default sensor model has an uncalibrated
// hard-iron offset.
#include <gtest/gtest.h>

#include <string>

#include "../recording/temp_file.hpp"
#include "quatd/fusion/error_metrics.hpp"
#include "quatd/fusion/filter.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"
#include "quatd/sim/generator.hpp"
#include "quatd/sim/sim_log.hpp"

namespace quatd::sim {
namespace {

fusion::ErrorRms fuse_against_truth(const std::string& path, bool use_mag) {
  recording::Reader reader(path);
  const recording::ImuColumns cols(reader.header(), reader.path());
  fusion::Params params;
  params.use_mag = use_mag;
  fusion::Filter filter(params);
  fusion::ErrorRms rms;
  std::size_t n = 0;
  while (const auto* row = reader.next()) {
    const auto r = cols.record(*row);
    filter.update({recording::seconds_to_ns(r.t_s), r.gyro, r.accel, r.mag});
    // Skip the filter's first seconds of convergence.
    if (++n > 500) rms.add(fusion::orientation_error(filter.orientation(), *r.truth));
  }
  return rms;
}

std::string write(const testing::TempDir& dir, Motion motion, bool mag, bool noise = true) {
  SimConfig c;  // default (consumer MEMS) noise
  if (!noise) c.sensors = SensorModel::ideal();
  c.motion = motion;
  c.duration_s = 60.0;
  c.with_mag = mag;
  Generator g(c);
  std::string path = dir.file(std::string(to_string(motion)) + ".csv");
  write_sim_log(g, path, "sim_fusion_test");
  return path;
}

TEST(SimulatedFusion, GentleSineMotionStaysWithinRegressionBounds) {
  testing::TempDir dir;
  const auto rms = fuse_against_truth(write(dir, Motion::kSine, true), true);
  EXPECT_GT(rms.count(), 5000u);
  EXPECT_LT(rms.inclination_deg(), 1.5);  // measured 0.7° with the default parameters
  EXPECT_LT(rms.total_deg(), 25.0);       // heading: includes the uncalibrated hard-iron offset
}

// With perfect sensors every correction points at the truth: a filter that is off here by
// more than a fraction of a degree disagrees with the generator about a convention.
TEST(SimulatedFusion, NoiseFreeLogFusesToItsTruth) {
  testing::TempDir dir;
  const auto rms = fuse_against_truth(write(dir, Motion::kSine, true, false), true);
  EXPECT_LT(rms.total_deg(), 0.5);
}

TEST(SimulatedFusion, SixDimensionalTiltStaysWithinRegressionBounds) {
  testing::TempDir dir;
  for (const Motion m : {Motion::kSine, Motion::kConing, Motion::kRandom}) {
    const auto rms = fuse_against_truth(write(dir, m, false), false);
    EXPECT_LT(rms.inclination_deg(), 1.5) << to_string(m);  // measured 0.7–0.8°
  }
}

TEST(SimulatedFusion, VehicleTiltStaysWithinRegressionBounds) {
  testing::TempDir dir;
  const auto rms = fuse_against_truth(write(dir, Motion::kVehicle, true), true);
  // Linear accelerations up to ~3 m/s² mislead a gravity-only tilt correction by several
  // degrees; the bound is about that, not about a good result.
  EXPECT_LT(rms.inclination_deg(), 12.0);
}

}  // namespace
}  // namespace quatd::sim
