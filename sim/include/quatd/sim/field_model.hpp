// SPDX-License-Identifier: MIT
// FieldModel: the earth's magnetic field (magnitude, dip, declination) plus disturbances.
#pragma once

#include <vector>

#include "quatd/fusion/quaternion.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::sim {

/// A field added during [start_s, end_s): in the earth frame (a magnet near a fixed sensor
/// position) or the sensor frame (a magnet carried with the sensor, e.g. a motor).
struct FieldDisturbance {
  enum class Frame { kEarth, kSensor };
  double start_s = 0.0;  ///< s, inclusive
  double end_s = 0.0;    ///< s, exclusive
  fusion::Vec3 field_ut;
  Frame frame = Frame::kEarth;
};

struct FieldModel {
  double magnitude_ut = 50.0;     ///< µT (the earth's field is 25–65 µT)
  double inclination_deg = 60.0;  ///< dip below the horizontal, positive down (northern
                                  ///< hemisphere; central Europe ≈ 64°)
  double declination_deg = 0.0;   ///< magnetic north east of true north, degrees
  std::vector<FieldDisturbance> disturbances;

  /// The undisturbed field in ENU: B (cos I sin D, cos I cos D, −sin I), µT.
  [[nodiscard]] fusion::Vec3 earth_field() const noexcept;
  /// The field the sensor sees at time t with orientation q (sensor → earth), µT, sensor frame.
  [[nodiscard]] fusion::Vec3 sensor_field(double t_s, const fusion::Quaternion& q) const noexcept;
};

}  // namespace quatd::sim
