// SPDX-License-Identifier: MIT
// Snapshot: what the pipeline knows after one sample — the record every client format is
// encoded from.
#pragma once

#include <cstdint>

#include "quatd/drivers/sample.hpp"
#include "quatd/fusion/quaternion.hpp"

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
};

}  // namespace quatd::daemon
