// SPDX-License-Identifier: MIT
// ImuSample: what the filter consumes, one gyro/accelerometer (and maybe magnetometer) sample.
#pragma once

#include <cstdint>
#include <optional>

#include "quatd/fusion/vec3.hpp"

namespace quatd::fusion {

struct ImuSample {
  std::int64_t t_ns = 0;    ///< sample time, monotonic clock, nanoseconds
  Vec3 gyro;                ///< angular velocity in the sensor frame, rad/s
  Vec3 accel;               ///< specific force in the sensor frame, m/s² (+9.81 up at rest)
  std::optional<Vec3> mag;  ///< magnetic field in the sensor frame, µT, when measured
  /// A channel reached the end of its range (the driver's kSampleSaturated): the true value
  /// is unknown, beyond the one read.
  bool saturated = false;
  /// Forward speed of a vehicle the sensor is fixed to, along sensor x, m/s (wheel odometry,
  /// GNSS), when known: the filter then removes the acceleration of the vehicle's motion from
  /// the accelerometer (speed_aiding.hpp). Absent, the filter is exactly the unaided one.
  std::optional<double> speed_m_s{};
};

}  // namespace quatd::fusion
