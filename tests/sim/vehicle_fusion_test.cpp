// SPDX-License-Identifier: MIT
// The simulated car against its exact truth: its speed column, the sign conventions of the
// vehicle acceleration the filter removes (docs/vehicle.md), and the tilt error of the filter
// with and without speed aiding over 300 s on several seeds. The bounds sit with margin above
// what the filter measures (scripts/eval-vehicle.sh prints the figures).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "../recording/temp_file.hpp"
#include "quatd/fusion/error_metrics.hpp"
#include "quatd/fusion/filter.hpp"
#include "quatd/fusion/speed_aiding.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"
#include "quatd/sim/generator.hpp"
#include "quatd/sim/sim_log.hpp"

namespace quatd::sim {
namespace {

using fusion::Vec3;

SimConfig car(double duration_s, std::uint64_t seed, bool noise) {
  SimConfig c;
  c.motion = Motion::kVehicle;
  c.duration_s = duration_s;
  c.seed = seed;
  c.with_mag = false;
  if (!noise) {
    c.sensors = SensorModel::ideal();
    c.motion_params.vibration_mps2 = 0.0;  // no vertical shaking: the body follows the path
    c.motion_params.vibration_dps = 0.0;
  }
  return c;
}

// In body axes the car's acceleration is dv/dt x̂ + ω × v x̂, and the specific force minus it
// is gravity's reaction alone: checked against the generator's exact truth (its linear
// acceleration in the earth frame, rotated by the true orientation).
TEST(SimulatedVehicle, SpecificForceLessTheVehicleAccelerationIsGravity) {
  Generator g(car(120.0, 1, false));
  std::optional<SimSample> prev;
  double max_lateral = 0.0;
  while (const auto s = g.next()) {
    ASSERT_TRUE(s->speed_m_s);
    if (prev) {
      const double dt = static_cast<double>(s->sample.t_ns - prev->sample.t_ns) * 1e-9;
      const double dv = (*s->speed_m_s - *prev->speed_m_s) / dt;
      const Vec3 a = fusion::body_x_motion_acceleration(*s->speed_m_s, dv, s->omega_true);
      const Vec3 gravity = fusion::rotate(fusion::conjugate(s->truth), Vec3{0, 0, kGravity});
      const Vec3 residual = s->sample.accel - a - gravity;
      // The gyro rate is the one of the interval, the speed difference is a backward one:
      // both are half a sample off the instant, which the tolerance allows for.
      ASSERT_LT(fusion::norm(residual), 0.05) << "t_ns = " << s->sample.t_ns;
      max_lateral = std::max(max_lateral, std::fabs(a.y));
    }
    prev = s;
  }
  EXPECT_GT(max_lateral, 2.0);  // the car really turns
}

TEST(SimulatedVehicle, LogCarriesTheTrueSpeed) {
  testing::TempDir dir;
  const std::string path = dir.file("car.csv");
  Generator g(car(30.0, 2, true));
  write_sim_log(g, path, "vehicle_fusion_test");
  g.restart();
  recording::Reader reader(path);
  const recording::ImuColumns cols(reader.header(), reader.path());
  ASSERT_TRUE(cols.has_speed());
  std::size_t n = 0;
  while (const auto* row = reader.next()) {
    const auto r = cols.record(*row);
    const auto s = g.next();
    ASSERT_TRUE(s && r.speed_m_s);
    ASSERT_EQ(*r.speed_m_s, *s->speed_m_s) << n;  // shortest round-trip numbers: exact
    ++n;
  }
  EXPECT_EQ(n, 3000u);
}

struct Tilt {
  double rms_deg, max_deg;
};

Tilt fuse(const SimConfig& c, bool vehicle, bool aid) {
  fusion::Params p;
  p.use_mag = false;
  p.vehicle = vehicle;
  fusion::Filter f(p);
  Generator g(c);
  fusion::ErrorRms e;
  while (const auto s = g.next()) {
    fusion::ImuSample in = s->sample.imu();
    if (aid) in.speed_m_s = s->speed_m_s;
    f.update(in);
    e.add(fusion::orientation_error(f.orientation(), s->truth));
  }
  return {e.inclination_deg(), e.inclination_max_deg()};
}

TEST(SimulatedVehicle, TiltStaysWithinTheTargetsWithAndWithoutSpeedOverSeveralSeeds) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const SimConfig c = car(300.0, seed, true);
    const Tilt plain = fuse(c, false, false);
    const Tilt gated = fuse(c, true, false);
    const Tilt aided = fuse(c, false, true);
    // Measured (scripts/eval-vehicle.sh): plain ~6.9° RMS / 13.3° max, vehicle mode ~0.9° /
    // 1.8°, speed aiding ~0.87° / 1.7°.
    EXPECT_GT(plain.rms_deg, 4.0) << seed;  // the problem the other two solve
    EXPECT_LT(gated.rms_deg, 2.0) << seed;
    EXPECT_LT(gated.max_deg, 4.0) << seed;
    EXPECT_LT(aided.rms_deg, 1.2) << seed;
    EXPECT_LT(aided.max_deg, 3.0) << seed;
  }
}

}  // namespace
}  // namespace quatd::sim
