// SPDX-License-Identifier: MIT
// Pipeline: one sample in, one Snapshot out — calibration, then fusion, then the tare
// rotation. No I/O; the daemon's loop owns the source and the publisher around it.
#pragma once

#include <cstdint>
#include <optional>

#include "quatd/daemon/calibration.hpp"
#include "quatd/daemon/snapshot.hpp"
#include "quatd/daemon/validity.hpp"
#include "quatd/fusion/filter.hpp"

namespace quatd::daemon {

/// Samples the drivers flagged (drivers::SampleFlag), counted since start (status "events").
struct SampleEventCounts {
  std::uint64_t saturated = 0;
  std::uint64_t after_gap = 0;
  std::uint64_t time_estimated = 0;
};

class Pipeline {
 public:
  Pipeline(const Calibration& calibration, const fusion::Params& params);

  /// Calibrates and fuses `raw`; the result stays available as last().
  const Snapshot& process(const drivers::Sample& raw) noexcept;
  [[nodiscard]] const std::optional<Snapshot>& last() const noexcept { return last_; }
  [[nodiscard]] std::uint64_t samples() const noexcept { return next_seq_; }

  [[nodiscard]] const fusion::Filter& filter() const noexcept { return filter_; }
  [[nodiscard]] fusion::Vec3 gyro_bias() const noexcept { return filter_.state().gyro_bias; }
  void set_gyro_bias(const fusion::Vec3& b) noexcept { filter_.set_gyro_bias(b); }
  [[nodiscard]] const SampleEventCounts& events() const noexcept { return events_; }
  [[nodiscard]] const ValidityTracker& validity() const noexcept { return validity_; }

  /// CLOCK_REALTIME − CLOCK_MONOTONIC, ns, for the UTC stamp of the samples that follow;
  /// nullopt when the samples are not on the host's monotonic clock (no UTC stamp).
  void set_realtime_offset(std::optional<std::int64_t> offset_ns) noexcept {
    realtime_offset_ns_ = offset_ns;
  }

  /// SIGHUP: new parameters and calibration, the filter state kept.
  void reconfigure(const Calibration& calibration, const fusion::Params& params) noexcept;

  /// Control commands (docs/protocol.md).
  void reset() noexcept { filter_.reset(); }
  /// Heading of the fused (untared) orientation, degrees counter-clockwise from east (ENU).
  void set_heading_deg(double deg) noexcept;
  /// Makes the current orientation the identity: a body-side rotation applied from now on.
  void tare() noexcept;

 private:
  Calibration calibration_;
  fusion::Filter filter_;
  fusion::Quaternion tare_;
  std::uint64_t next_seq_ = 0;
  std::optional<Snapshot> last_;
  ValidityTracker validity_;
  SampleEventCounts events_;
  std::optional<std::int64_t> realtime_offset_ns_;
};

/// The record flags that describe the filter after a sample (client::FrameFlag bits 0–6).
std::uint16_t flags_from(const fusion::Diagnostics& d, bool rejected, bool had_mag,
                         bool use_mag) noexcept;
/// The event bits (client::kFlagSaturated, kFlagAfterGap, kFlagTimeEstimated) of a driver's
/// drivers::SampleFlag bits.
std::uint16_t event_flags(std::uint32_t sample_flags) noexcept;

}  // namespace quatd::daemon
