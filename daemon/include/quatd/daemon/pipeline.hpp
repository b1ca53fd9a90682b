// SPDX-License-Identifier: MIT
// Pipeline: one sample in, one Snapshot out — calibration, then fusion, then the tare
// rotation. No I/O; the daemon's loop owns the source and the publisher around it.
#pragma once

#include <cstdint>
#include <optional>

#include "quatd/daemon/calibration.hpp"
#include "quatd/daemon/frames.hpp"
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
  /// The calibration applied before the filter.
  [[nodiscard]] const Calibration& calibration() const noexcept { return calibration_; }
  void set_mag_calibration(const fusion::MagCalSnapshot& s) noexcept {
    filter_.set_mag_calibration(s);
  }
  /// Time the sensor has been judged at rest (where the bias is learnt), s, since start.
  [[nodiscard]] double rest_seconds() const noexcept { return rest_s_; }
  [[nodiscard]] const SampleEventCounts& events() const noexcept { return events_; }
  [[nodiscard]] const ValidityTracker& validity() const noexcept { return validity_; }

  /// CLOCK_REALTIME − CLOCK_MONOTONIC, ns, for the UTC stamp of the samples that follow;
  /// nullopt when the samples are not on the host's monotonic clock (no UTC stamp).
  void set_realtime_offset(std::optional<std::int64_t> offset_ns) noexcept {
    realtime_offset_ns_ = offset_ns;
  }

  /// SIGHUP: new parameters and calibration, the filter state kept.
  void reconfigure(const Calibration& calibration, const fusion::Params& params) noexcept;

  /// Magnetic declination, degrees east of true north (output.declination_deg): in 9D, once
  /// the heading is tied to magnetic north, the output is turned so that north is true north.
  void set_declination_deg(double deg) noexcept;

  /// Control commands (docs/protocol.md "Heading and tare").
  /// Starts over: the orientation, the tare and the set heading are forgotten; the gyro bias,
  /// the magnetic reference, the calibration and the declination are kept.
  void reset() noexcept;
  /// Makes the (untared) yaw seen in frame `f` equal `deg` from now on. An offset about the
  /// vertical kept in front of the filter, so in 9D the filter keeps tracking north and the
  /// set heading stays (a heading relative to magnetic or, with a declination, true north).
  void set_heading_deg(double deg, EarthFrame f = EarthFrame::kEnu) noexcept;
  /// Makes the current attitude the identity, in every output frame, until reset or the next
  /// tare (records then carry the rotation since the tare, Snapshot::tared).
  void tare() noexcept;
  [[nodiscard]] bool tared() const noexcept { return tare_.has_value(); }
  /// The set_heading offset, radians about the vertical (ENU, counter-clockwise).
  [[nodiscard]] double heading_offset_rad() const noexcept;

  /// How long a speed from set_speed() is used: 1 s of sample time, longer than the gap
  /// between updates of any odometry or GNSS receiver (≥ 1 Hz) and short enough that a client
  /// that stopped sending cannot steer the tilt for long with a stale speed.
  static constexpr std::int64_t kAidHoldNs = 1'000'000'000;
  /// The `aid` command: forward speed (m/s) for the samples of the next kAidHoldNs (counted
  /// from the latest sample's time). A source's own speed (a replay's column) wins.
  void set_speed(double speed_m_s) noexcept;
  /// The client's speed while it holds, nullopt once dropped.
  [[nodiscard]] std::optional<double> aid_speed() const noexcept {
    return aid_ ? std::optional<double>(aid_->speed_m_s) : std::nullopt;
  }

 private:
  Calibration calibration_;
  fusion::Filter filter_;
  /// Sensor → ENU as published before the tare: declination and set_heading applied.
  [[nodiscard]] fusion::Quaternion untared() const noexcept;

  fusion::Quaternion heading_offset_;  ///< about ENU z, in front of the filter
  double declination_rad_ = 0.0;
  std::optional<fusion::Quaternion> tare_;  ///< the untared attitude at the tare
  std::uint64_t next_seq_ = 0;
  double rest_s_ = 0.0;
  std::optional<Snapshot> last_;
  struct Aid {
    double speed_m_s;
    std::optional<std::int64_t> since_ns;  ///< time of the first sample that used it
  };
  std::optional<Aid> aid_;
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
