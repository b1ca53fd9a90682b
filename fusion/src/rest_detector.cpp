// SPDX-License-Identifier: MIT
// Rest detection after Laidig & Seel 2023 (§ rest detection): a sample counts as still when
// its deviation from a short low-pass is small for both sensors; rest is declared only after
// that has held for a minimum time, which keeps slow smooth motion from passing as rest. The
// extra bound on the low-passed gyro keeps a steady turn about the vertical (constant gyro and
// accelerometer) from being mistaken for rest and learned as bias.
#include "quatd/fusion/rest_detector.hpp"

namespace quatd::fusion {

bool RestDetector::update(const RestCoefficients& c, const Vec3& gyro, const Vec3& accel,
                          double dt_s) noexcept {
  if (!primed) {
    gyro_lp = gyro;
    accel_lp = accel;
    primed = true;
    still_for_s = 0.0;
    rest = false;
    return rest;
  }
  gyro_lp += c.alpha * (gyro - gyro_lp);
  accel_lp += c.alpha * (accel - accel_lp);
  accel_dev_sq = squared_norm(accel - accel_lp);
  const bool still = squared_norm(gyro - gyro_lp) < c.gyro_dev_sq &&
                     accel_dev_sq < c.accel_dev_sq && squared_norm(gyro_lp) < c.gyro_lp_max_sq;
  still_for_s = still ? still_for_s + dt_s : 0.0;
  rest = still_for_s >= c.min_duration_s;
  return rest;
}

}  // namespace quatd::fusion
