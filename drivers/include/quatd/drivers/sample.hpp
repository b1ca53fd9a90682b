// SPDX-License-Identifier: MIT
// Sample: one reading of an IMU as every source delivers it, in SI units and the sensor frame.
#pragma once

#include <cstdint>
#include <optional>

#include "quatd/fusion/imu_sample.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::drivers {

/// Bits of Sample::flags.
enum SampleFlag : std::uint32_t {
  kSampleSaturated = 1u << 0,      ///< a channel reached the end of its range
  kSampleTimeEstimated = 1u << 1,  ///< the time was derived (no data-ready edge / device clock)
  kSampleAfterGap = 1u << 2,       ///< samples were lost just before this one
  /// The stream starts again here (a replay's next pass): the motion does not continue from
  /// the sample before, and the filter starts a new segment (fusion::Filter::restart_segment).
  kSampleNewSegment = 1u << 3,
};

struct Sample {
  std::int64_t t_ns = 0;            ///< host CLOCK_MONOTONIC (or log time on a raw replay), ns
  fusion::Vec3 gyro;                ///< rad/s
  fusion::Vec3 accel;               ///< m/s², specific force
  std::optional<fusion::Vec3> mag;  ///< µT
  std::optional<double> temp_c;     ///< °C
  std::uint32_t flags = 0;          ///< SampleFlag bits
  /// Forward speed along sensor x, m/s, when the source knows it (a replayed log's `speed`
  /// column, docs/vehicle.md).
  std::optional<double> speed_m_s{};

  /// What the filter takes; a saturated sample's accelerometer is kept out of the tilt estimate.
  [[nodiscard]] fusion::ImuSample imu() const noexcept {
    fusion::ImuSample s{t_ns, gyro, accel, mag, (flags & kSampleSaturated) != 0};
    s.speed_m_s = speed_m_s;
    return s;
  }
};

}  // namespace quatd::drivers
