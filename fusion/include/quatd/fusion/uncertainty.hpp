// SPDX-License-Identifier: MIT
// The filter's own estimate of how wrong its orientation is: a variance of the tilt error and
// one of the heading error, each from a two-state (angle, gyro-bias) error model propagated
// with the gyro's noise and shrunk by the filter's own correction gains (docs/uncertainty.md).
// A few scalars per channel, not a Kalman covariance; it never feeds back into the estimate.
#pragma once

#include <array>
#include <cstddef>

namespace quatd::fusion {

/// The largest heading variance reported, rad²: (100 rad)², far beyond any meaningful heading
/// (a uniform heading has π²/3 ≈ 3.3 rad²). In 6D the heading is unobservable and its variance
/// grows without limit; it is held at this cap, finite, so that JSON (which has no infinity)
/// can carry it.
inline constexpr double kHeadingVarianceCap = 1e4;

/// How wrong the orientation may be, in the earth frame (ENU).
struct Uncertainty {
  /// Variance of each horizontal component of the tilt error (the rotation error about east
  /// and about north, assumed independent and alike), rad².
  double tilt_var_rad2 = 0.0;
  /// Variance of the heading error (rotation error about the vertical), rad². In 6D: of the
  /// drift since the heading was initialised, growing without limit up to kHeadingVarianceCap.
  double heading_var_rad2 = 0.0;

  /// Earth-frame (ENU) 3×3 rotation-error covariance, rad², row-major, the convention of the
  /// ROS sensor_msgs/Imu orientation_covariance: diag(tilt, tilt, heading).
  [[nodiscard]] std::array<double, 9> covariance_enu() const noexcept;
  /// 95 % bound of the inclination error (the angle between the estimated and the true
  /// vertical): with both tilt components N(0, σ²) the inclination is Rayleigh(σ), whose 95 %
  /// quantile is σ·√(−2 ln 0.05) = 2.4477 σ.
  [[nodiscard]] double incl95_rad() const noexcept;
  /// 95 % bound of the heading error: 1.96 σ (two-sided normal).
  [[nodiscard]] double head95_rad() const noexcept;
};

/// One error channel (tilt: per horizontal axis; heading: the vertical axis): the variance of
/// the angle error, of the gyro-bias error that drives it, and their covariance. A plain value,
/// part of Filter::State.
struct ErrorChannel {
  double angle_var = 0.0;  ///< rad²
  double cross = 0.0;      ///< angle–bias covariance, rad²/s
  double bias_var = 0.0;   ///< (rad/s)²

  /// The variances `t_s` later with no correction: the angle integrates the bias error and
  /// white rate noise of spectral density `rate_psd` ((rad/s)²/Hz); the bias error walks with
  /// density `bias_psd` ((rad/s²)²/Hz).
  [[nodiscard]] ErrorChannel propagated(double t_s, double rate_psd,
                                        double bias_psd) const noexcept;
  /// A correction x⁺ = x − K (x_angle − z) with gain K = (k, k_bias) toward a measurement of
  /// error variance `r` (rad²); Joseph form, exact for any gain: P⁺ = (I−KH)P(I−KH)ᵀ + K r Kᵀ.
  void correct(double k, double k_bias, double r) noexcept;
  /// The bias estimate moved toward a measurement of the bias: b⁺ = (1−α) b + α m, with m's
  /// error variance `r` ((rad/s)²).
  void learn_bias(double alpha, double r) noexcept;

  friend constexpr bool operator==(const ErrorChannel&, const ErrorChannel&) = default;
};

/// How often an error stayed within its bound, and how sharp the bound was: the check of an
/// Uncertainty against the truth (quatctl eval --uncertainty, the tests).
class BoundCoverage {
 public:
  /// One sample's error and its bound, both ≥ 0, same unit.
  void add(double error, double bound) noexcept {
    within_ += error <= bound ? 1U : 0U;
    bound_sum_ += bound;
    error_sq_sum_ += error * error;
    ++count_;
  }
  [[nodiscard]] std::size_t count() const noexcept { return count_; }
  /// The fraction of samples whose error was within the bound (NaN with none).
  [[nodiscard]] double fraction_within() const noexcept;
  [[nodiscard]] double mean_bound() const noexcept;
  [[nodiscard]] double rms_error() const noexcept;

 private:
  std::size_t count_ = 0;
  std::size_t within_ = 0;
  double bound_sum_ = 0.0;
  double error_sq_sum_ = 0.0;
};

}  // namespace quatd::fusion
