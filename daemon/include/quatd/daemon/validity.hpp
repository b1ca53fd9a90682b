// SPDX-License-Identifier: MIT
// Validity: the state flags of a record (docs/protocol.md "flags"), which a controller can act
// on because they change only when the estimate's trustworthiness does — unlike the filter's
// per-window verdicts (accel_rejected, mag_rejected, no_mag), which flicker with the motion.
#pragma once

#include <cstdint>
#include <optional>

#include "quatd/fusion/filter.hpp"

namespace quatd::daemon {

/// The hysteresis times of the state flags, seconds of sample time.
struct ValidityTimes {
  /// Magnetometer samples arriving but none used for this long: mag_disturbed.
  double mag_disturbed_after_s = 1.0;
  /// mag_disturbed clears after magnetometer samples have been used for this long in all.
  double mag_recovered_after_s = 2.0;
  /// No magnetometer sample for this long (or none configured): mode_6d.
  double no_mag_after_s = 2.0;
};

/// What one sample tells the tracker (after the filter has taken it).
struct ValidityInput {
  std::int64_t t_ns = 0;
  const fusion::Diagnostics* diag = nullptr;
  const fusion::State* state = nullptr;
  const fusion::Params* params = nullptr;
  bool had_mag = false;  ///< this sample carried a magnetometer reading
};

/// Number of changes of each state flag since start (status "validity").
struct ValidityChanges {
  std::uint64_t attitude_valid = 0;
  std::uint64_t heading_valid = 0;
  std::uint64_t mag_disturbed = 0;
  std::uint64_t mode_6d = 0;
  std::uint64_t heading_initializing = 0;
};

class ValidityTracker {
 public:
  explicit ValidityTracker(const ValidityTimes& times = {}) : times_(times) {}

  /// The state flag bits (client::kFlagAttitudeValid … kFlagHeadingInitializing) after `in`.
  std::uint16_t update(const ValidityInput& in) noexcept;
  /// The bits of the latest update().
  [[nodiscard]] std::uint16_t flags() const noexcept { return flags_; }
  [[nodiscard]] const ValidityChanges& changes() const noexcept { return changes_; }

 private:
  void count_changes(std::uint16_t now) noexcept;

  ValidityTimes times_;
  std::uint16_t flags_ = 0;
  bool first_ = true;
  ValidityChanges changes_;
  std::uint64_t reinitialisations_ = 0;
  std::optional<std::int64_t> last_mag_ns_;       // latest sample with a magnetometer reading
  std::optional<std::int64_t> last_mag_used_ns_;  // latest one the heading was corrected with
  std::optional<std::int64_t> prev_t_ns_;
  bool mag_disturbed_ = false;
  double used_since_disturbed_s_ = 0.0;
};

}  // namespace quatd::daemon
