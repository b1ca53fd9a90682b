// SPDX-License-Identifier: MIT
// MagCalibrator: the magnetometer's hard and soft iron, learned while the filter runs, from the
// motion itself. The gyro says how the field must turn in the sensor frame between two
// instants; the magnetometer shows how it did. docs/calibration.md, "Online calibration",
// derives the estimator.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "quatd/fusion/mat3.hpp"
#include "quatd/fusion/quaternion.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::fusion {

/// Parameters of the estimator: 5 of the traceless symmetric soft-iron correction, 3 of the
/// offset d = T b (the hard iron b seen through the correction T), and the magnetometer's lag
/// behind the gyro (s).
inline constexpr int kMagCalParams = 9;

/// Derived once from Params.
struct MagCalCoefficients {
  bool enabled = false;
  bool soft_iron = false;          ///< fit the soft iron too (else only the offset)
  double sin_sq_half_min = 0.0;    ///< a pair needs at least this rotation: sin²(θ_min / 2)
  double pair_max_s = 1.0;         ///< an anchor older than this is dropped without a pair, s
  double forget = 1.0;             ///< factor on the information per pair (memory of pairs)
  double inv_residual_var = 1.0;   ///< 1 / the variance of one pair's residual, 1/µT²
  double prior_offset_info = 0.0;  ///< 1 / σ² of the a-priori hard iron, 1/µT²
  double prior_soft_info = 0.0;    ///< 1 / σ² of the a-priori soft-iron terms
  double prior_lag_info = 0.0;     ///< 1 / σ² of the a-priori lag, 1/s²
  double apply_var = 0.0;          ///< the estimate is applied once its offset variance is below
  std::int64_t solve_interval_ns = 0;  ///< the estimate is solved for at most this often
};

/// What is applied, to be kept across restarts: the parameters in the estimator's order (E's
/// a, b, p, q, s; d; τ) and their variances.
struct MagCalSnapshot {
  std::array<double, kMagCalParams> params{};
  double offset_var = 0.0;  ///< µT², the largest per axis
  double lag_var = 0.0;     ///< s²
  friend bool operator==(const MagCalSnapshot&, const MagCalSnapshot&) = default;
};

/// The estimate and its information (a plain comparable struct, part of the filter's State).
struct MagCalibrator {
  /// Σ of the weighted normal equations, upper triangle row by row, and the right-hand side.
  std::array<double, kMagCalParams*(kMagCalParams + 1) / 2> info{};
  std::array<double, kMagCalParams> rhs{};
  double info_rss = 0.0;    ///< Σ w |y0|²: with info and rhs, the residual at any estimate
  double info_rows = 0.0;   ///< Σ w · 3: the weighted number of residual rows
  double info_scale = 1.0;  ///< info, rhs, info_rss, info_rows are all times this (see update)
  /// The solution: T = I + E (E symmetric, trace 0), d; and the a-priori estimate it is drawn
  /// toward where the motion says nothing (zero: the calibration applied before the filter).
  std::array<double, kMagCalParams> theta{};
  std::array<double, kMagCalParams> prior{};
  /// What apply() uses: the estimate, once it is good enough (MagCalCoefficients::apply_var),
  /// else what was applied before.
  Mat3 correction = Mat3::identity();  ///< T
  Vec3 offset;                         ///< d, µT
  bool applied = false;
  double lag_s = 0.0;       ///< τ: a sample shows the field of τ earlier, s
  double offset_var = 0.0;  ///< the estimate's largest offset variance, µT² (0: none yet)
  double lag_var = 0.0;     ///< the variance of the lag as applied, s²
  // The anchor sample a pair is formed against.
  bool anchor_valid = false;
  Vec3 anchor_mag;
  Vec3 anchor_rate;
  Quaternion anchor_q_gyro;
  std::int64_t anchor_t_ns = 0;
  double residual_mean_sq = 0.0;  ///< running mean of the whitened squared residual
  std::uint64_t pairs = 0;        ///< pairs used since the start
  std::int64_t solve_t_ns = 0;    ///< the instant of the last solve

  /// The calibrated field, T m − d = T (m − b), brought forward by the lag at the body rate
  /// `rate` (rad/s, sensor frame): the field turns as −rate × c in the sensor frame.
  [[nodiscard]] Vec3 apply(const Vec3& m, const Vec3& rate) const noexcept {
    const Vec3 c = correction * m - offset;
    return c - lag_s * cross(rate, c);
  }
  /// The hard iron b = T⁻¹ d, µT, sensor frame.
  [[nodiscard]] Vec3 hard_iron() const noexcept;
  /// How wrong the applied offset may be, per axis, µT²: the estimate's variance plus how far
  /// what is applied lies from the estimate (all of the prior before the first estimate).
  [[nodiscard]] double applied_offset_var(const MagCalCoefficients& c) const noexcept;

  /// One magnetometer sample `m` (sensor frame) with the body rate and the gyro orientation
  /// (sensor → almost-inertial) at its instant. When what apply() does changed, returns the
  /// sample as it was calibrated before the change (the caller judges how far it moved).
  std::optional<Vec3> update(const MagCalCoefficients& c, const Vec3& m, const Vec3& rate,
                             const Quaternion& q_gyro, std::int64_t t_ns) noexcept;
  /// The gyro orientation is no longer continuous (a new segment): no pair across it.
  void break_chain() noexcept { anchor_valid = false; }
  /// The body frame turns by r (Filter::rotate_body): the learned correction follows.
  void rotate_body(const Quaternion& r) noexcept;
  /// What is applied now.
  [[nodiscard]] MagCalSnapshot snapshot() const noexcept;
  /// Starts again from `s` (a saved snapshot): it is the prior and the estimate, applied when
  /// `apply_it`; the information is forgotten.
  void restart_from(const MagCalSnapshot& s, bool apply_it) noexcept;
  /// Divides the sums by info_scale (then 1).
  void rescale_info() noexcept;

  friend bool operator==(const MagCalibrator&, const MagCalibrator&) = default;
};

}  // namespace quatd::fusion
