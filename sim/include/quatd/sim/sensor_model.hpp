// SPDX-License-Identifier: MIT
// SensorModel: how a real IMU's readings differ from the truth — noise, bias, bias drift,
// scale, misalignment, quantisation, saturation — per channel, plus timing faults.
#pragma once

#include <cstdint>
#include <random>

#include "quatd/fusion/mat3.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::sim {

/// One triaxial channel. "unit" is the channel's: rad/s (gyro), m/s² (accel), µT (mag).
/// Reading = quantise(saturate(M · diag(1 + scale_error) · T · true + bias(t) + noise)).
struct ChannelModel {
  double noise_density = 0.0;  ///< white noise, unit/√Hz: per-sample σ = density · √rate_hz
  fusion::Vec3 bias;           ///< constant bias at t = 0, unit
  double bias_walk = 0.0;      ///< bias random walk, unit/√s: per-step σ = bias_walk · √dt
  fusion::Vec3 scale_error;    ///< per-axis scale factor error, fraction (0.01 = +1 %)
  /// Axis non-orthogonality, rad: y leans toward x by .x, z toward x by .y and toward y by .z
  /// (M is lower triangular with these below the diagonal).
  fusion::Vec3 misalignment_rad;
  /// T: any further linear distortion, e.g. a magnetometer's soft iron (symmetric, 0.85–1.15
  /// on the diagonal for a part on a PCB) or an accelerometer's cross-axis coupling. With
  /// `bias` as the hard iron or offset, a calibration inverts exactly this model.
  fusion::Mat3 matrix = fusion::Mat3::identity();
  double lsb = 0.0;    ///< quantisation step, unit; 0 = none
  double range = 0.0;  ///< full scale ±range, unit (readings clip, flagged); 0 = unlimited
};

/// Faults a sensor develops at a given time, as a redundant set of IMUs must detect them: each
/// is off while its time is negative.
struct SensorFaults {
  fusion::Vec3 gyro_bias_step;     ///< added to the gyro from gyro_bias_step_s on, rad/s
  double gyro_bias_step_s = -1.0;  ///< s
  int gyro_stuck_axis = -1;        ///< 0, 1, 2: x, y, z repeats its reading from gyro_stuck_s on
  double gyro_stuck_s = -1.0;      ///< s
  double dropout_start_s = -1.0;   ///< no sample in [dropout_start_s, dropout_end_s), s
  double dropout_end_s = -1.0;
};

struct SensorModel {
  ChannelModel gyro;
  ChannelModel accel;
  ChannelModel mag;
  double jitter_s = 0.0;          ///< σ of the sample-time jitter around k / rate, s (clipped
                                  ///< to ±0.4 of a period so times stay increasing)
  double drop_probability = 0.0;  ///< chance that a sample is lost (the truth still moves on)
  SensorFaults faults;            ///< faults the sensor develops during the run

  /// Perfect sensors: readings are the truth, times exactly k / rate.
  static SensorModel ideal() noexcept { return {}; }
  /// A modest consumer MEMS IMU (orders of magnitude from the data sheets of InvenSense
  /// ICM-20948 / Bosch BMI160 class parts: gyro ≈ 0.005–0.015 °/s/√Hz, accel ≈ 150–300 µg/√Hz,
  /// 16-bit output at ±2000 °/s and ±16 g, a magnetometer of 0.15 µT/LSB).
  static SensorModel consumer_mems() noexcept;
};

/// The evolving state of one channel (its drifting bias) and its random numbers.
class ChannelSimulator {
 public:
  explicit ChannelSimulator(const ChannelModel& model) noexcept;
  /// One reading of `truth` after a step of dt_s; `saturated` is set when a value clipped.
  fusion::Vec3 read(const fusion::Vec3& truth, double dt_s, double rate_hz, std::mt19937_64& rng,
                    bool& saturated) noexcept;
  [[nodiscard]] const fusion::Vec3& bias() const noexcept { return bias_; }

 private:
  ChannelModel model_;
  fusion::Mat3 transfer_;  // misalignment · scale
  fusion::Vec3 bias_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace quatd::sim
