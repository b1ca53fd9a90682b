// SPDX-License-Identifier: MIT
// Snapshot: what the pipeline knows after one sample — the record every client format is
// encoded from.
#pragma once

#include <cstdint>
#include <optional>

#include "quatd/drivers/sample.hpp"
#include "quatd/fusion/quaternion.hpp"
#include "quatd/fusion/uncertainty.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::daemon {

struct Snapshot {
  std::uint64_t seq = 0;  ///< 0 for the first sample since the daemon started, then +1
  drivers::Sample raw;    ///< the sample as the source delivered it (before calibration)
  /// Body → ENU after calibration, fusion, declination and set_heading; after a tare, the
  /// rotation since the tare instead, about ENU axes (see `tared`).
  fusion::Quaternion q;
  /// q is relative to the tare: a client's frame F expresses it in F's axes on both sides
  /// (c_F ⊗ q ⊗ c_F*), so the tared attitude reads as the identity in every frame.
  bool tared = false;
  std::uint16_t flags = 0;  ///< client::FrameFlag bits (kFlagStale is added at send time)
  /// Angular velocity after calibration minus the filter's gyro bias, in the body frame of `q`
  /// (after mounting and tare), rad/s.
  fusion::Vec3 rate;
  /// Specific force rotated to ENU by the filter's orientation, minus gravity (0, 0, g): the
  /// gravity-free acceleration of the body in ENU, m/s².
  fusion::Vec3 lin_acc_enu;
  /// The same acceleration in the body frame of `q`, m/s².
  fusion::Vec3 lin_acc_body;
  /// Realtime (CLOCK_REALTIME) instant of the measurement, ns since 1970; nullopt when the
  /// sample's time is not on the host's monotonic clock (a replay with time=log).
  std::optional<std::int64_t> utc_ns;
  /// How wrong q may be (docs/uncertainty.md).
  fusion::Uncertainty uncertainty;
};

}  // namespace quatd::daemon
