// SPDX-License-Identifier: MIT
// Generator: synthetic IMU samples with exact truth, from a motion profile, a field model and
// a sensor model.
//
// Conventions (docs/simulation.md):
// - truth q(t) is sensor → earth, earth ENU (z up);
// - the gyro sample at t_k is the body rate held constant over (t_{k−1}, t_k] (the profile's
//   rate at the middle of the interval), and the truth is integrated from exactly those rates
//   with fusion::integrate over dt = (t_k − t_{k−1}) in integer ns · 1e-9, so integrating the
//   noise-free gyro of a log reproduces its truth to the last bit;
// - accelerometer (specific force) = Rᵀ (g + a_lin), g = (0, 0, 9.80665) m/s², a_lin the
//   profile's linear acceleration in the earth frame: +9.81 on the up axis at rest;
// - magnetometer = Rᵀ m_E (+ disturbances), µT.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "quatd/drivers/sample.hpp"
#include "quatd/fusion/quaternion.hpp"
#include "quatd/sim/field_model.hpp"
#include "quatd/sim/motion.hpp"
#include "quatd/sim/sensor_model.hpp"

namespace quatd::sim {

/// Standard gravity, m/s² (the specific force at rest points up with this magnitude).
inline constexpr double kGravity = 9.80665;

struct SimConfig {
  Motion motion = Motion::kSine;
  MotionParams motion_params;
  double rate_hz = 100.0;            ///< sample rate, Hz, > 0
  std::optional<double> duration_s;  ///< length, s; nullopt = endless
  std::uint64_t seed = 1;            ///< one seed drives every random number
  SensorModel sensors = SensorModel::consumer_mems();
  std::string noise_name = "default";  ///< how `sensors` was chosen, for the log's metadata
  FieldModel field;
  bool with_mag = true;  ///< false: no magnetometer readings (6D)
  /// A magnetometer reading on every mag_every-th sample only (k % mag_every == 0), as with a
  /// magnetometer slower than the gyro; the others have none (empty cells in a log). ≥ 1.
  unsigned mag_every = 1;
};

/// One generated sample and the truth behind it.
struct SimSample {
  drivers::Sample sample;           ///< what the sensor reports (t_ns from 0, ns)
  fusion::Quaternion truth;         ///< sensor → earth at sample.t_ns
  fusion::Vec3 omega_true;          ///< rad/s, the body rate over (t_{k−1}, t_k]
  fusion::Vec3 accel_earth;         ///< linear acceleration, earth frame, m/s² (no gravity)
  fusion::Vec3 position_earth;      ///< m
  std::optional<double> speed_m_s;  ///< vehicle: true speed along body x, m/s
};

class Generator {
 public:
  /// Throws std::invalid_argument naming the parameter for a bad configuration.
  explicit Generator(const SimConfig& config);

  /// The next sample, or nullopt after duration_s. Dropped samples are skipped (counted) and
  /// the next one carries drivers::kSampleAfterGap.
  std::optional<SimSample> next();
  /// Back to t = 0 with the same random numbers: the same samples again.
  void restart();

  [[nodiscard]] const SimConfig& config() const noexcept { return config_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }
  /// The number of sample slots (kept and dropped) in duration_s; nullopt when endless.
  [[nodiscard]] std::optional<std::uint64_t> slots() const noexcept { return slots_; }
  /// `key=value` lines describing the run (motion, rate_hz, seed, noise, field), for a log.
  [[nodiscard]] std::vector<std::string> metadata() const;

 private:
  SimConfig config_;
  std::unique_ptr<MotionProfile> motion_;
  std::optional<std::uint64_t> slots_;
  std::mt19937_64 rng_;
  ChannelSimulator gyro_, accel_, mag_;
  std::uint64_t k_ = 0;
  std::int64_t last_t_ns_ = 0;
  fusion::Quaternion q_;
  std::uint64_t dropped_ = 0;
  std::optional<double> stuck_value_;  ///< the stuck gyro axis's reading, once stuck

  /// The sensor faults of config_.sensors.faults due at t_s.
  void apply_faults(double t_s, fusion::Vec3& gyro);
};

}  // namespace quatd::sim
