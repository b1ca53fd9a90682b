// SPDX-License-Identifier: MIT
// Calibration: the fixed corrections applied to every sample before fusion (config
// [calibration]): sensor errors first, in the sensor frame, then the mounting rotation.
#pragma once

#include "quatd/drivers/sample.hpp"
#include "quatd/fusion/mat3.hpp"
#include "quatd/fusion/quaternion.hpp"

namespace quatd::daemon {

struct Calibration {
  /// Sensor → body rotation (unit); the published orientation is then body → earth.
  /// Default identity.
  fusion::Quaternion mounting;
  /// Subtracted from the gyro, rad/s, sensor frame. Default 0.
  fusion::Vec3 gyro_bias;
  /// a' = accel_matrix · (a − accel_offset); offset m/s², matrix unitless. Default 0 / I.
  fusion::Vec3 accel_offset;
  fusion::Mat3 accel_matrix = fusion::Mat3::identity();
  /// m' = mag_soft_iron · (m − mag_hard_iron); hard iron µT, soft iron unitless. Default 0 / I.
  fusion::Vec3 mag_hard_iron;
  fusion::Mat3 mag_soft_iron = fusion::Mat3::identity();

  /// The corrected sample (time, temperature and flags unchanged). The identity calibration
  /// returns the sample bit for bit.
  [[nodiscard]] drivers::Sample apply(const drivers::Sample& s) const noexcept;
  [[nodiscard]] bool is_identity() const noexcept;
};

}  // namespace quatd::daemon
