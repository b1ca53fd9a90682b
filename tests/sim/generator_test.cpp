// SPDX-License-Identifier: MIT
// Generator: the truth conventions (gyro ↔ truth, accel, mag), closed-form checks of the
// profiles, the sensor model and reproducibility.
#include "quatd/sim/generator.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>
#include <vector>

#include "../recording/temp_file.hpp"
#include "../support/test_units.hpp"
#include "quatd/fusion/mat3.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"
#include "quatd/sim/sim_log.hpp"
#include "quatd/sim/sim_options.hpp"

namespace quatd::sim {
namespace {

using fusion::Quaternion;
using fusion::Vec3;
using ::testing::HasSubstr;

using quatd::test_units::kDeg;

SimConfig ideal(Motion m, double duration_s, double rate_hz = 100.0) {
  SimConfig c;
  c.motion = m;
  c.duration_s = duration_s;
  c.rate_hz = rate_hz;
  c.sensors = SensorModel::ideal();
  c.noise_name = "none";
  return c;
}

/// What apply_sim_options says of `k=v` alone, or "no error".
std::string sim_option_error(const std::string& k, const std::string& v) {
  SimConfig c;
  try {
    apply_sim_options(c, {{k, v}});
  } catch (const std::invalid_argument& e) {
    return std::string(e.what());
  }
  return std::string("no error");
}

std::vector<SimSample> run(const SimConfig& c) {
  Generator g(c);
  std::vector<SimSample> out;
  while (auto s = g.next())
    out.push_back(*s);
  return out;
}

void expect_near(const Vec3& a, const Vec3& b, double tol, const char* what, std::size_t i) {
  ASSERT_NEAR(a.x, b.x, tol) << what << " sample " << i;
  ASSERT_NEAR(a.y, b.y, tol) << what << " sample " << i;
  ASSERT_NEAR(a.z, b.z, tol) << what << " sample " << i;
}

Vec3 to_sensor(const Quaternion& q, const Vec3& v_earth) {
  // Through the matrix, not through rotate(), so that the check does not reuse the code path.
  return fusion::transpose(fusion::to_matrix(q)) * v_earth;
}

// Integrating the noise-free gyro the way a filter does (dt from integer-ns times) must give the
// truth bit for bit, also with jittered sample times, over a long run.
TEST(Generator, NoiseFreeGyroIntegratesToTheTruthExactlyOverLongRuns) {
  for (const Motion m : {Motion::kRandom, Motion::kConing, Motion::kVehicle}) {
    SimConfig c = ideal(m, 1000.0, 200.0);
    c.sensors.jitter_s = 1e-4;
    Generator g(c);
    auto first = g.next();
    ASSERT_TRUE(first);
    Quaternion q = first->truth;
    std::int64_t last = first->sample.t_ns;
    std::size_t n = 1;
    while (auto s = g.next()) {
      q = fusion::integrate(q, s->sample.gyro, static_cast<double>(s->sample.t_ns - last) * 1e-9);
      last = s->sample.t_ns;
      ASSERT_EQ(q, s->truth) << to_string(m) << " sample " << n;
      ++n;
    }
    EXPECT_EQ(n, 200'000u);
  }
}

// The same through a written log, as `quatctl fuse` reads it: times and values survive the
// text round trip.
TEST(Generator, LogGyroIntegratesToTheLogTruth) {
  testing::TempDir dir;
  SimConfig c = ideal(Motion::kRandom, 60.0, 250.0);
  c.sensors.jitter_s = 5e-5;
  Generator g(c);
  const std::string path = dir.file("sim.csv");
  EXPECT_EQ(write_sim_log(g, path, "test"), 15'000u);
  recording::Reader reader(path);
  const recording::ImuColumns cols(reader.header(), reader.path());
  ASSERT_TRUE(cols.has_truth());
  EXPECT_EQ(reader.header().meta("rate_hz"), "250");
  EXPECT_EQ(reader.header().meta("motion"), "random");
  std::optional<Quaternion> q;
  std::int64_t last = 0;
  double worst = 0.0;
  while (const auto* row = reader.next()) {
    const auto r = cols.record(*row);
    const std::int64_t t = recording::seconds_to_ns(r.t_s);
    q = q ? fusion::integrate(*q, r.gyro, static_cast<double>(t - last) * 1e-9) : *r.truth;
    last = t;
    worst = std::max(worst, fusion::angle_between(*q, *r.truth));
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(Generator, RotationMatchesTheClosedFormExactRotation) {
  SimConfig c = ideal(Motion::kRotation, 10.0);
  c.motion_params.axis = {1, 2, -2};
  c.motion_params.rate_dps = 90.0;
  c.motion_params.roll_deg = 30.0;
  const Quaternion q0 = fusion::from_euler({0, 0, 30 * kDeg});
  for (const auto& s : run(c)) {
    const double t = static_cast<double>(s.sample.t_ns) * 1e-9;
    const Quaternion expect = q0 * fusion::from_axis_angle({1, 2, -2}, 90 * kDeg * t);
    ASSERT_LT(fusion::angle_between(s.truth, expect), 1e-9) << t;
  }
}

// q(t) = Rz(Ωt) Rx(α) Rz(−Ωt): the integrated truth follows the closed form (midpoint rule,
// error O(dt²)), and the tilt of z stays α.
TEST(Generator, ConingFollowsItsClosedForm) {
  SimConfig c = ideal(Motion::kConing, 10.0, 1000.0);
  const double a = c.motion_params.cone_deg * kDeg, w = 2 * std::numbers::pi * 0.5;
  for (const auto& s : run(c)) {
    const double t = static_cast<double>(s.sample.t_ns) * 1e-9;
    const Quaternion rz = fusion::from_axis_angle({0, 0, 1}, w * t);
    const Quaternion expect = rz * fusion::from_axis_angle({1, 0, 0}, a) * fusion::conjugate(rz);
    ASSERT_LT(fusion::angle_between(s.truth, expect), 1e-4) << t;
  }
}

TEST(Generator, SineSwingsEachAxisByItsAmplitude) {
  SimConfig c = ideal(Motion::kSine, 20.0, 1000.0);
  c.motion_params.amplitude_deg = {0, 25, 0};  // one axis: the angle is then A sin(2πft)
  c.motion_params.frequency_hz = {0, 0.4, 0};
  for (const auto& s : run(c)) {
    const double t = static_cast<double>(s.sample.t_ns) * 1e-9;
    const double angle = 25 * kDeg * std::sin(2 * std::numbers::pi * 0.4 * t);
    ASSERT_LT(fusion::angle_between(s.truth, fusion::from_axis_angle({0, 1, 0}, angle)), 1e-6);
  }
}

TEST(Generator, AccelIsGravityUpAtRest) {
  SimConfig c = ideal(Motion::kStatic, 1.0);
  const auto level = run(c);
  ASSERT_EQ(level.size(), 100u);
  EXPECT_EQ(level[50].sample.accel, (Vec3{0, 0, 9.80665}));
  EXPECT_EQ(level[50].sample.gyro, Vec3{});
  c.motion_params.pitch_deg = -90.0;  // about ENU y, +90° would turn x down; −90° turns it up
  const auto up = run(c);
  EXPECT_NEAR(up[10].sample.accel.x, 9.80665, 1e-12);
  EXPECT_NEAR(up[10].sample.accel.z, 0.0, 1e-12);
}

// a_lin against the second difference of the position (an independent derivative of the
// closed-form path), then the accelerometer against Rᵀ (g + a_lin) through the matrix.
TEST(Generator, VehicleAccelIsTheSecondDerivativeOfItsPathPlusGravity) {
  const auto motion = make_motion(Motion::kVehicle, MotionParams{}, 1);
  const double h = 1e-3;
  for (double t = 0.0; t < 120.0; t += 0.37) {
    const Vec3 d2 = (motion->at(t + h).position_earth - 2.0 * motion->at(t).position_earth +
                     motion->at(t - h).position_earth) /
                    (h * h);
    expect_near(motion->at(t).accel_earth, d2, 2e-3, "a_lin", static_cast<std::size_t>(t));
  }
  const auto samples = run(ideal(Motion::kVehicle, 120.0));
  double max_a = 0.0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& s = samples[i];
    expect_near(s.sample.accel, to_sensor(s.truth, Vec3{0, 0, 9.80665} + s.accel_earth), 1e-9,
                "accel", i);
    max_a = std::max(max_a, std::hypot(s.accel_earth.x, s.accel_earth.y));
  }
  EXPECT_GT(max_a, 0.5);  // the car really accelerates, brakes and turns
  EXPECT_LT(max_a, 5.0);
}

TEST(Generator, VehicleFacesAlongItsVelocity) {
  const auto samples = run(ideal(Motion::kVehicle, 120.0));
  for (std::size_t i = 1; i + 1 < samples.size(); i += 10) {
    const Vec3 v = samples[i + 1].position_earth - samples[i - 1].position_earth;
    if (*samples[i].speed_m_s < 0.5) continue;  // parked, or just pulling away
    const Vec3 forward = fusion::rotate(samples[i].truth, {1, 0, 0});
    ASSERT_LT(fusion::angle_between(Vec3{v.x, v.y, 0}, Vec3{forward.x, forward.y, 0}), 2.0 * kDeg)
        << i;
  }
}

TEST(Generator, MagIsTheEarthFieldInTheSensorFrame) {
  SimConfig c = ideal(Motion::kRandom, 5.0);
  c.field.declination_deg = 10.0;
  const Vec3 m_e = c.field.earth_field();
  EXPECT_NEAR(fusion::norm(m_e), 50.0, 1e-12);
  EXPECT_NEAR(std::asin(-m_e.z / 50.0), 60.0 * kDeg, 1e-12);  // dips down by the inclination
  EXPECT_NEAR(std::atan2(m_e.x, m_e.y), 10.0 * kDeg, 1e-12);  // east of north by declination
  for (const auto& s : run(c)) {
    ASSERT_TRUE(s.sample.mag);
    expect_near(*s.sample.mag, to_sensor(s.truth, m_e), 1e-9, "mag", 0);
  }
  c.with_mag = false;
  EXPECT_FALSE(run(c)[3].sample.mag.has_value());
}

TEST(Generator, AddsDisturbancesInTheirFrameAndWindowOnly) {
  SimConfig c = ideal(Motion::kRotation, 3.0);
  c.motion_params.axis = {1, 1, 0};
  const Vec3 d{10, -5, 20};
  c.field.disturbances.push_back({1.0, 2.0, d, FieldDisturbance::Frame::kEarth});
  c.field.disturbances.push_back({1.5, 2.5, d, FieldDisturbance::Frame::kSensor});
  const Vec3 m_e = c.field.earth_field();
  for (const auto& s : run(c)) {
    const double t = static_cast<double>(s.sample.t_ns) * 1e-9;
    Vec3 expect = to_sensor(s.truth, m_e + ((t >= 1.0 && t < 2.0) ? d : Vec3{}));
    if (t >= 1.5 && t < 2.5) expect += d;
    expect_near(*s.sample.mag, expect, 1e-9, "mag", static_cast<std::size_t>(t * 100));
  }
}

TEST(SensorModel, WhiteNoiseHasTheDensityTimesRootRate) {
  SimConfig c = ideal(Motion::kStatic, 200.0, 100.0);
  c.sensors.gyro.noise_density = 1e-3;
  c.sensors.gyro.bias = {0.01, 0, 0};
  double sum = 0, sum_sq = 0;
  const auto samples = run(c);
  for (const auto& s : samples) {
    sum += s.sample.gyro.x;
    sum_sq += s.sample.gyro.x * s.sample.gyro.x;
  }
  const double n = static_cast<double>(samples.size());
  const double mean = sum / n;
  const double sd = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.01, 4 * 1e-2 / std::sqrt(n));
  EXPECT_NEAR(sd, 1e-3 * std::sqrt(100.0), 0.03 * 1e-2);  // 20000 samples: ±1.5 % is 3σ
}

TEST(SensorModel, BiasWalksWithTheRootOfTime) {
  // Over many seeds, the bias change after T seconds has σ = walk · √T.
  double sum_sq = 0;
  const int seeds = 200;
  for (int seed = 0; seed < seeds; ++seed) {
    SimConfig c = ideal(Motion::kStatic, 4.0, 50.0);
    c.seed = static_cast<std::uint64_t>(seed);
    c.sensors.accel.bias_walk = 0.01;
    const auto samples = run(c);
    const double change = samples.back().sample.accel.x - samples.front().sample.accel.x;
    sum_sq += change * change;
  }
  const double sd = std::sqrt(sum_sq / seeds);
  EXPECT_NEAR(sd, 0.01 * std::sqrt(199.0 / 50.0), 0.2 * 0.02);  // 200 draws: ±10 % ≈ 2σ
}

TEST(SensorModel, ScalesMisalignsQuantisesAndSaturates) {
  SimConfig c = ideal(Motion::kRotation, 1.0);
  c.motion_params.axis = {0, 0, 1};
  c.motion_params.rate_dps = 3000.0;
  c.sensors.gyro.range = 2000.0 * kDeg;
  c.sensors.accel.scale_error = {0, 0, 0.01};
  c.sensors.accel.misalignment_rad = {0, 0.002, 0};  // z leans toward x
  c.sensors.mag.lsb = 0.15;
  const auto s = run(c)[20];
  EXPECT_DOUBLE_EQ(s.sample.gyro.z, 2000.0 * kDeg);
  EXPECT_TRUE(s.sample.flags & drivers::kSampleSaturated);
  EXPECT_NEAR(s.sample.accel.z, 9.80665 * 1.01, 1e-12);
  EXPECT_NEAR(s.sample.accel.x, 0.0, 1e-12);  // x stays x; only z picked up a part of x (0)
  for (const double v : {s.sample.mag->x, s.sample.mag->y, s.sample.mag->z})
    EXPECT_NEAR(v / 0.15, std::round(v / 0.15), 1e-9);
  c.motion = Motion::kStatic;
  c.motion_params.pitch_deg = -90.0;  // gravity on x: misalignment leaks 0.002 of it into z
  const auto tilted = run(c)[5];
  EXPECT_NEAR(tilted.sample.accel.z, 0.002 * 9.80665, 1e-9);
}

TEST(SensorModel, DropsSamplesAndJittersTimesWithinBounds) {
  SimConfig c = ideal(Motion::kSine, 100.0, 100.0);
  c.sensors.drop_probability = 0.1;
  c.sensors.jitter_s = 1e-3;  // large against 10 ms: clipping at ±4 ms is exercised
  Generator g(c);
  std::int64_t last = -1;
  std::size_t kept = 0, flagged = 0;
  while (auto s = g.next()) {
    if (last >= 0) {
      const std::int64_t dt = s->sample.t_ns - last;
      ASSERT_GE(dt, 2'000'000);
      const bool gap = s->sample.flags & drivers::kSampleAfterGap;
      flagged += gap ? 1 : 0;
      if (!gap) {
        ASSERT_LE(dt, 18'000'000);
      }
    }
    last = s->sample.t_ns;
    ++kept;
  }
  EXPECT_EQ(kept + g.dropped(), 10'000u);
  EXPECT_NEAR(static_cast<double>(g.dropped()), 1000.0, 100.0);
  EXPECT_GT(flagged, 800u);
}

TEST(SensorFaults, ABiasStepAStuckAxisAndADropoutStartWhenTheySay) {
  SimConfig c = ideal(Motion::kSine, 4.0, 100.0);
  apply_sim_options(c, {{"gyro_bias_step", "0.1,0,-0.05"},
                        {"gyro_bias_step_s", "1"},
                        {"gyro_stuck", "y"},
                        {"gyro_stuck_s", "2"},
                        {"dropout_s", "3,3.5"}});
  SimConfig clean = ideal(Motion::kSine, 4.0, 100.0);
  const auto faulty = run(c);
  const auto truth = run(clean);
  ASSERT_EQ(faulty.size() + 50, truth.size());  // the half second of dropout
  std::optional<double> stuck;
  bool after_gap_seen = false;
  for (std::size_t i = 0, j = 0; i < faulty.size(); ++i, ++j) {
    while (truth[j].sample.t_ns != faulty[i].sample.t_ns)
      ++j;
    const double t = static_cast<double>(faulty[i].sample.t_ns) * 1e-9;
    ASSERT_FALSE(t >= 3.0 && t < 3.5) << "a sample inside the dropout at " << t;
    const Vec3 d = faulty[i].sample.gyro - truth[j].sample.gyro;
    const Vec3 step = t >= 1.0 ? Vec3{0.1, 0.0, -0.05} : Vec3{};
    ASSERT_NEAR(d.x, step.x, 1e-12) << t;
    ASSERT_NEAR(d.z, step.z, 1e-12) << t;
    if (t < 2.0) {
      ASSERT_NEAR(d.y, step.y, 1e-12) << t;
    } else {
      if (!stuck) stuck = faulty[i].sample.gyro.y;
      ASSERT_EQ(faulty[i].sample.gyro.y, *stuck) << t;
    }
    if (faulty[i].sample.flags & drivers::kSampleAfterGap) {
      after_gap_seen = true;
      EXPECT_NEAR(t, 3.5, 1e-9);
    }
  }
  EXPECT_TRUE(after_gap_seen);
  // The sine moves y: a stuck reading differs from the truth after a while.
  EXPECT_GT(std::abs(faulty.back().sample.gyro.y - truth.back().sample.gyro.y), 1e-3);
  EXPECT_THAT(sim_option_error("gyro_stuck", "w"), HasSubstr("gyro_stuck"));
  EXPECT_THAT(sim_option_error("dropout_s", "2,1"), HasSubstr("dropout_s"));
  EXPECT_THAT(sim_option_error("gyro_bias_step_s", "-1"), HasSubstr("gyro_bias_step_s"));
}

TEST(SensorModel, TheSeedFixesEveryNumber) {
  SimConfig c;
  c.motion = Motion::kRandom;
  c.duration_s = 5.0;
  const auto a = run(c);
  const auto b = run(c);
  Generator g(c);
  for (int i = 0; i < 10; ++i)
    g.next();
  g.restart();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].sample.t_ns, b[i].sample.t_ns);
    ASSERT_EQ(a[i].sample.gyro, b[i].sample.gyro);
    ASSERT_EQ(a[i].sample.mag, b[i].sample.mag);
    ASSERT_EQ(a[i].truth, b[i].truth);
  }
  EXPECT_EQ(g.next()->sample.accel, a[0].sample.accel);
  c.seed = 2;
  EXPECT_NE(run(c)[100].sample.gyro, a[100].sample.gyro);
  EXPECT_NE(run(c)[100].truth, a[100].truth);  // the random motion itself changes too
}

TEST(Generator, ASlowerMagnetometerLeavesEmptyCellsBetweenReadings) {
  testing::TempDir dir;
  SimConfig c = ideal(Motion::kSine, 1.0);
  c.mag_every = 4;
  Generator g(c);
  const std::string path = dir.file("m.csv");
  write_sim_log(g, path, "test");
  recording::Reader reader(path);
  EXPECT_EQ(reader.header().meta("mag_rate_hz"), "25");
  const recording::ImuColumns cols(reader.header(), reader.path());
  std::size_t n = 0, with_mag = 0;
  while (const auto* row = reader.next()) {
    const auto r = cols.record(*row);
    EXPECT_EQ(r.mag.has_value(), n % 4 == 0) << n;
    with_mag += r.mag ? 1 : 0;
    ++n;
  }
  EXPECT_EQ(n, 100u);
  EXPECT_EQ(with_mag, 25u);
}

TEST(SensorModel, AnUncalibratedMagnetometerIsSoftIronTimesTheFieldPlusHardIron) {
  // The model a calibration inverts: reading = T · truth + b, exactly.
  SimConfig c = ideal(Motion::kRandom, 2.0);
  apply_sim_options(c, {{"mag_bias", "24,-17,31"},
                        {"mag_matrix", "1.1,0.05,-0.03,0.05,0.9,0.06,-0.03,0.06,1.04"},
                        {"accel_bias", "0.3,-0.2,0.1"},
                        {"accel_matrix", "1.02,0,0,0,0.99,0.01,0,0.01,1"}});
  const fusion::Mat3 t =
      fusion::Mat3::from_rows({1.1, 0.05, -0.03}, {0.05, 0.9, 0.06}, {-0.03, 0.06, 1.04});
  const fusion::Mat3 ta = fusion::Mat3::from_rows({1.02, 0, 0}, {0, 0.99, 0.01}, {0, 0.01, 1});
  const Vec3 m_e = c.field.earth_field();
  for (const auto& s : run(c)) {
    expect_near(*s.sample.mag, t * to_sensor(s.truth, m_e) + Vec3{24, -17, 31}, 1e-9, "mag", 0);
    const Vec3 g = to_sensor(s.truth, Vec3{0, 0, 9.80665} + s.accel_earth);
    expect_near(s.sample.accel, ta * g + Vec3{0.3, -0.2, 0.1}, 1e-9, "accel", 0);
  }
  SimConfig d;
  EXPECT_THROW(apply_sim_options(d, {{"mag_matrix", "1,0,0,0,1,0,0,0,0"}}), std::invalid_argument);
  EXPECT_THROW(apply_sim_options(d, {{"accel_matrix", "1,0,0"}}), std::invalid_argument);
}

TEST(SimOptions, SetEveryFieldOfASensorChannelByName) {
  SimConfig c;
  apply_sim_options(c, {{"noise", "none"},
                        {"gyro_noise_density", "0.001"},
                        {"accel_bias", "0.1,0.2,0.3"},
                        {"mag_lsb", "0.3"},
                        {"gyro_range", "10"},
                        {"accel_misalignment_rad", "0.001,0,0"},
                        {"mag_every", "5"}});
  EXPECT_DOUBLE_EQ(c.sensors.gyro.noise_density, 0.001);
  EXPECT_EQ(c.sensors.accel.bias, (Vec3{0.1, 0.2, 0.3}));
  EXPECT_DOUBLE_EQ(c.sensors.mag.lsb, 0.3);
  EXPECT_DOUBLE_EQ(c.sensors.gyro.range, 10.0);
  EXPECT_DOUBLE_EQ(c.sensors.accel.misalignment_rad.x, 0.001);
  EXPECT_EQ(c.mag_every, 5u);
  EXPECT_DOUBLE_EQ(c.sensors.accel.noise_density, 0.0);  // untouched by the others
  SimConfig d;
  EXPECT_THROW(apply_sim_options(d, {{"gyro_noise_density", "-1"}}), std::invalid_argument);
  EXPECT_THROW(apply_sim_options(d, {{"mag_every", "0"}}), std::invalid_argument);
  EXPECT_THROW(apply_sim_options(d, {{"mag_every", "2.5"}}), std::invalid_argument);
}

TEST(SimOptions, SetTheConfigAndNameBadKeysAndValues) {
  SimConfig c;
  apply_sim_options(c, {{"jitter_s", "0.001"},
                        {"noise", "none"},
                        {"motion", "coning"},
                        {"axis", "1,2,3"},
                        {"disturbance_ut", "1,2,3"},
                        {"disturbance_frame", "sensor"}});
  EXPECT_EQ(c.motion, Motion::kConing);
  EXPECT_DOUBLE_EQ(c.sensors.jitter_s, 0.001);  // noise=none went first
  EXPECT_DOUBLE_EQ(c.sensors.gyro.noise_density, 0.0);
  EXPECT_EQ(c.motion_params.axis, (Vec3{1, 2, 3}));
  ASSERT_EQ(c.field.disturbances.size(), 1u);
  EXPECT_EQ(c.field.disturbances[0].frame, FieldDisturbance::Frame::kSensor);
  EXPECT_THAT(sim_option_error("motion", "wobble"), HasSubstr("motion"));
  EXPECT_THAT(sim_option_error("rate", "0"), HasSubstr("rate"));
  EXPECT_THAT(sim_option_error("rate", "fast"), HasSubstr("rate"));
  EXPECT_THAT(sim_option_error("axis", "1,2"), HasSubstr("axis"));
  EXPECT_THAT(sim_option_error("seed", "-3"), HasSubstr("seed"));
  EXPECT_THAT(sim_option_error("colour", "red"), HasSubstr("colour"));
  EXPECT_THROW(Generator([] {
                 SimConfig cc;
                 cc.motion = Motion::kVehicle;
                 cc.motion_params.speed_mod = 5.0;
                 return cc;
               }()),
               std::invalid_argument);
}

}  // namespace
}  // namespace quatd::sim
