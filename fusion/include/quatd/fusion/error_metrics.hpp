// SPDX-License-Identifier: MIT
// The BROAD benchmark's orientation error metrics (Laidig et al., Data 6(7), 2021).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "quatd/fusion/quaternion.hpp"

namespace quatd::fusion {

/// Error between an estimate and the truth, both sensor → earth, expressed in the earth frame
/// as e = est ⊗ truth*. All angles in radians, in [0, π].
struct OrientationError {
  double total_rad = 0.0;        ///< 2 acos|e_w|: the whole rotation between the two
  double heading_rad = 0.0;      ///< 2 atan|e_z / e_w|: the part about the vertical
  double inclination_rad = 0.0;  ///< 2 acos √(e_w² + e_z²): tilt, blind to a heading offset
};

OrientationError orientation_error(const Quaternion& estimate, const Quaternion& truth) noexcept;

/// Root-mean-square of OrientationErrors, in degrees.
class ErrorRms {
 public:
  void add(const OrientationError& e) noexcept {
    total_sq_ += e.total_rad * e.total_rad;
    heading_sq_ += e.heading_rad * e.heading_rad;
    inclination_sq_ += e.inclination_rad * e.inclination_rad;
    inclination_max_ = std::max(inclination_max_, e.inclination_rad);
    ++count_;
  }
  [[nodiscard]] std::size_t count() const noexcept { return count_; }
  [[nodiscard]] double total_deg() const noexcept { return rms_deg(total_sq_); }
  [[nodiscard]] double heading_deg() const noexcept { return rms_deg(heading_sq_); }
  [[nodiscard]] double inclination_deg() const noexcept { return rms_deg(inclination_sq_); }
  /// The largest inclination error added, deg (NaN before any).
  [[nodiscard]] double inclination_max_deg() const noexcept {
    return count_ ? inclination_max_ * 180.0 / std::numbers::pi : std::nan("");
  }

 private:
  [[nodiscard]] double rms_deg(double sum_sq) const noexcept {
    return count_ ? std::sqrt(sum_sq / static_cast<double>(count_)) * 180.0 / std::numbers::pi
                  : std::nan("");
  }
  double total_sq_ = 0.0;
  double heading_sq_ = 0.0;
  double inclination_sq_ = 0.0;
  double inclination_max_ = 0.0;
  std::size_t count_ = 0;
};

}  // namespace quatd::fusion
