// SPDX-License-Identifier: MIT
// The orientation filter: exact gyro integration corrected toward gravity (and magnetic north)
// by slerping part of the way, as Params (what the user sets) / Coefficients (derived once
// from Params) / State (a plain value that can be saved, restored, compared).
#pragma once

#include <cstdint>
#include <optional>

#include "quatd/fusion/imu_sample.hpp"
#include "quatd/fusion/quaternion.hpp"

namespace quatd::fusion {

/// What the user tunes. Defaults are the single parameter set used for every benchmark trial.
struct Params {
  double tau_acc_s = 3.0;        ///< tilt-correction time constant, s
  double tau_mag_s = 9.0;        ///< heading-correction time constant, s
  bool use_mag = true;           ///< use magnetometer samples when they come
  double max_gap_s = 0.5;        ///< a larger gap between samples re-initialises the filter, s
  double init_duration_s = 1.0;  ///< fast-convergence phase after (re)initialisation, s
};

/// What update() decided about one sample; flags a controller checks before trusting it.
struct Diagnostics {
  Vec3 gyro_bias;                       ///< current estimate, rad/s, sensor frame
  bool initialising = true;             ///< no tilt yet, or still in the fast-convergence phase
  bool rest = false;                    ///< the sensor is judged still
  bool accel_rejected = false;          ///< this accel sample was not used (body accelerating)
  bool mag_rejected = false;            ///< this mag sample was judged disturbed and not used
  bool mag_used = false;                ///< heading is currently tied to magnetic north
  std::uint64_t samples = 0;            ///< accepted samples
  std::uint64_t rejected_samples = 0;   ///< NaN/inf, or time not increasing
  std::uint64_t reinitialisations = 0;  ///< gaps longer than max_gap_s, or reset()
};

/// The filter's whole dynamic state; a State copied out and restored gives bit-identical output.
struct State {
  Quaternion q;    ///< sensor → earth (ENU)
  Vec3 gyro_bias;  ///< rad/s
  std::optional<std::int64_t> last_t_ns;
  bool tilt_initialised = false;
  bool heading_initialised = false;
  double time_since_init_s = 0.0;
  friend bool operator==(const State&, const State&) = default;
};

class Filter {
 public:
  explicit Filter(const Params& params = {});

  /// Feeds one sample. Never throws, never allocates, never does I/O. Samples with non-finite
  /// values or a time not after the previous one are rejected (counted) and change nothing.
  void update(const ImuSample& sample) noexcept;

  /// Sensor → earth (ENU; z up). In 6D (no magnetometer) heading starts at 0 and drifts freely.
  [[nodiscard]] Quaternion orientation() const noexcept { return state_.q; }
  [[nodiscard]] const Diagnostics& diagnostics() const noexcept { return diag_; }
  [[nodiscard]] const State& state() const noexcept { return state_; }
  [[nodiscard]] const Params& params() const noexcept { return params_; }

  void restore(const State& state) noexcept { state_ = state; }
  /// Forget the orientation (not the gyro bias) and initialise again from the next samples.
  void reset() noexcept;
  /// Rotate about the vertical so that the current heading becomes `yaw_rad` (ENU, from east).
  void set_heading(double yaw_rad) noexcept;
  void set_gyro_bias(const Vec3& bias_rad_s) noexcept { state_.gyro_bias = bias_rad_s; }
  /// Change the parameters without losing the state (SIGHUP reload).
  void set_params(const Params& params) noexcept { params_ = params; }

 private:
  Params params_;
  State state_;
  Diagnostics diag_;
};

}  // namespace quatd::fusion
