// SPDX-License-Identifier: MIT
#include "quatd/daemon/calibration.hpp"

namespace quatd::daemon {

bool Calibration::is_identity() const noexcept {
  return mounting == fusion::Quaternion::identity() && gyro_bias == fusion::Vec3{} &&
         accel_offset == fusion::Vec3{} && accel_matrix == fusion::Mat3::identity() &&
         mag_hard_iron == fusion::Vec3{} && mag_soft_iron == fusion::Mat3::identity();
}

drivers::Sample Calibration::apply(const drivers::Sample& s) const noexcept {
  // Skipping the arithmetic keeps an uncalibrated daemon bit-identical to `quatctl fuse`.
  if (is_identity()) return s;
  drivers::Sample out = s;
  out.gyro = fusion::rotate(mounting, s.gyro - gyro_bias);
  out.accel = fusion::rotate(mounting, accel_matrix * (s.accel - accel_offset));
  if (s.mag) out.mag = fusion::rotate(mounting, mag_soft_iron * (*s.mag - mag_hard_iron));
  return out;
}

}  // namespace quatd::daemon
