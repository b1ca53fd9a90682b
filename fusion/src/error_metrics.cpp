// SPDX-License-Identifier: MIT
#include "quatd/fusion/error_metrics.hpp"

#include <algorithm>
#include <cmath>

namespace quatd::fusion {

OrientationError orientation_error(const Quaternion& estimate, const Quaternion& truth) noexcept {
  const Quaternion e = canonical(normalized(estimate * conjugate(truth)));
  OrientationError r;
  // acos(|w|) loses precision for small angles; 2 atan2(|v|, |w|) is the same angle, exact.
  r.total_rad = 2.0 * std::atan2(norm(e.vec()), e.w);
  r.heading_rad = 2.0 * std::atan2(std::abs(e.z), e.w);
  // Inclination: acos(√(w² + z²)) = atan2(√(x² + y²), √(w² + z²)) for a unit e.
  r.inclination_rad = 2.0 * std::atan2(std::hypot(e.x, e.y), std::hypot(e.w, e.z));
  return r;
}

}  // namespace quatd::fusion
