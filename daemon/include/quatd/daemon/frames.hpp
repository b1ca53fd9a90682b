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
/// The orientation q (sensor → ENU) as sensor → F, canonical (w ≥ 0) when q is.
inline fusion::Quaternion orientation_in(EarthFrame f, const fusion::Quaternion& q_enu) noexcept {
  return f == EarthFrame::kEnu ? q_enu : enu_to(f) * q_enu;
}

}  // namespace quatd::daemon
