// SPDX-License-Identifier: MIT
#include "quatd/sim/field_model.hpp"

#include <cmath>
#include <numbers>

namespace quatd::sim {

fusion::Vec3 FieldModel::earth_field() const noexcept {
  constexpr double kDeg = std::numbers::pi / 180.0;
  const double inc = inclination_deg * kDeg;
  const double dec = declination_deg * kDeg;
  return magnitude_ut *
         fusion::Vec3{std::cos(inc) * std::sin(dec), std::cos(inc) * std::cos(dec), -std::sin(inc)};
}

fusion::Vec3 FieldModel::sensor_field(double t_s, const fusion::Quaternion& q) const noexcept {
  fusion::Vec3 earth = earth_field();
  fusion::Vec3 body;
  for (const auto& d : disturbances) {
    if (t_s < d.start_s || t_s >= d.end_s) continue;
    (d.frame == FieldDisturbance::Frame::kEarth ? earth : body) += d.field_ut;
  }
  return fusion::rotate(fusion::conjugate(q), earth) + body;
}

}  // namespace quatd::sim
