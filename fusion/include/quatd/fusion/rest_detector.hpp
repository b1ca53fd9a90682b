// SPDX-License-Identifier: MIT
// RestDetector: decides that the sensor is still when gyro and accelerometer stay close to
// their own low-passed values for long enough; the low-passed gyro is then the gyro bias.
#pragma once

#include "quatd/fusion/vec3.hpp"

namespace quatd::fusion {

/// Thresholds in SI units, derived once from Params and the sample period.
struct RestCoefficients {
  double alpha = 1.0;           ///< exponential low-pass gain per sample
  double gyro_dev_sq = 0.0;     ///< (rad/s)², |gyro − low-passed gyro|² must stay below
  double accel_dev_sq = 0.0;    ///< (m/s²)², |accel − low-passed accel|² must stay below
  double gyro_lp_max_sq = 0.0;  ///< (rad/s)², the low-passed gyro (≈ bias) must stay below
  double min_duration_s = 0.0;  ///< s, how long the conditions must hold
};

/// The detector's whole state; plain and comparable so it can be part of Filter::State.
struct RestDetector {
  Vec3 gyro_lp;               ///< rad/s, sensor frame
  Vec3 accel_lp;              ///< m/s², sensor frame
  double still_for_s = 0.0;   ///< s the conditions have held without a break
  double accel_dev_sq = 0.0;  ///< (m/s²)², |accel − accel_lp|² of the latest sample
  bool primed = false;        ///< the low-passes have been seeded with a sample
  bool rest = false;

  /// Feeds one sample; returns whether the sensor is at rest now.
  bool update(const RestCoefficients& c, const Vec3& gyro, const Vec3& accel, double dt_s) noexcept;
  friend constexpr bool operator==(const RestDetector&, const RestDetector&) = default;
};

}  // namespace quatd::fusion
