// SPDX-License-Identifier: MIT
// Output earth frames. The filter works in ENU; a client may ask for NED or NWU, which is the
// same orientation seen from other earth axes: q_F = c_F ⊗ q_ENU, where c_F is the fixed
// rotation that maps ENU coordinates of a vector to its F coordinates (earth side, left).
#pragma once

#include <optional>
#include <string_view>

#include "quatd/fusion/quaternion.hpp"

namespace quatd::daemon {

enum class EarthFrame {
  kEnu,  ///< x east, y north, z up (the filter's frame; default)
  kNed,  ///< x north, y east, z down
  kNwu,  ///< x north, y west, z up
};

/// "ENU", "NED", "NWU" (upper case, as in the protocol).
std::string_view to_string(EarthFrame f) noexcept;
/// Accepts the names above in any letter case; nullopt otherwise.
std::optional<EarthFrame> parse_earth_frame(std::string_view s) noexcept;

/// c_F: ENU coordinates → F coordinates (v_F = c_F ⊗ v_ENU ⊗ c_F*).
fusion::Quaternion enu_to(EarthFrame f) noexcept;
/// The orientation q (sensor → ENU) as sensor → F, canonical (w ≥ 0) when q is. A tared q (a
/// rotation relative to the tared attitude, about ENU axes) is expressed in F's axes on both
/// sides, c_F ⊗ q ⊗ c_F*, so that the tared attitude is the identity in every frame.
inline fusion::Quaternion orientation_in(EarthFrame f, const fusion::Quaternion& q_enu,
                                         bool tared = false) noexcept {
  if (f == EarthFrame::kEnu) return q_enu;
  const fusion::Quaternion c = enu_to(f);
  return tared ? c * q_enu * fusion::conjugate(c) : c * q_enu;
}

/// The ENU rotation that turns the heading seen in frame F by `delta_rad` (F's own sense of
/// yaw: counter-clockwise from above in ENU and NWU, clockwise in NED, whose z is down).
fusion::Quaternion heading_turn_in(EarthFrame f, double delta_rad) noexcept;

}  // namespace quatd::daemon
