// SPDX-License-Identifier: MIT
// calibrate(): a sensor calibration from recorded samples — gyro bias from the rests,
// accelerometer offset and matrix and magnetometer hard and soft iron from ellipsoid fits to
// still and slowly moving slices — with the figures that say how far to trust it, or the
// reasons (and what to do) when the data cannot support it. docs/calibration.md.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "quatd/calibration/blocks.hpp"
#include "quatd/fusion/mat3.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::calibration {

struct SensorSet {
  bool gyro = true;
  bool accel = true;
  bool mag = true;
};

/// The documented limits (docs/calibration.md "Quality"); a fit outside them is refused.
struct Limits {
  double block_s = 0.25;                ///< slice length
  double min_rest_s = 1.0;              ///< shortest rest
  double max_turn_deg = 20.0;           ///< a slice that turns more is not used for the fits
  double max_accel_resid = 1.0;         ///< m/s²: a slice that shakes more is not used
  std::size_t min_cells = 6;            ///< fewest occupied direction cells (of 100) for a fit
  std::size_t symmetric_cells = 12;     ///< from this many on, cross-axis terms are fitted too
  double min_spread = 0.15;             ///< SphereCoverage::spread() below this: a plane only
  double max_accel_residual_pct = 3.0;  ///< RMS of |a| − g, % of g
  double max_mag_residual_pct = 3.0;    ///< RMS of |m| − F, % of the field
  double max_dip_sd_deg = 4.0;          ///< the dip may not vary more (a disturbed field)
};

struct Quality {
  std::size_t samples = 0;
  std::size_t rests = 0;
  double rest_s = 0.0;
  std::size_t accel_points = 0;
  double accel_coverage_pct = 0.0;
  double accel_residual_pct = 0.0;  ///< of g
  std::string accel_model;          ///< "symmetric" or "diagonal"
  std::string accel_missing;        ///< the sensor axis ("+x", …) least often pointing up
  std::size_t mag_samples = 0;
  std::size_t mag_points = 0;
  double mag_coverage_pct = 0.0;
  std::string mag_missing;        ///< the sensor axis least often pointing along the field
  double mag_residual_pct = 0.0;  ///< of the field
  double field_ut = 0.0;
  double dip_deg = 0.0;
  double dip_sd_deg = 0.0;
};

struct CalibrationResult {
  SensorSet fitted{false, false, false};  ///< what was asked and succeeded
  fusion::Vec3 gyro_bias;
  fusion::Vec3 accel_offset;
  fusion::Mat3 accel_matrix = fusion::Mat3::identity();
  fusion::Vec3 mag_hard_iron;
  fusion::Mat3 mag_soft_iron = fusion::Mat3::identity();
  Quality quality;
  /// One line per sensor that could not be fitted: what is wrong and what to do. Empty when
  /// every requested sensor was fitted.
  std::vector<std::string> problems;
};

/// Fits the requested sensors. Never throws on bad data: problems lists why (non-finite
/// values, no rests, too few orientations, a disturbed field).
CalibrationResult calibrate(std::span<const CalSample> samples, const SensorSet& sensors,
                            const Limits& limits = {});

/// Standard gravity, m/s²: the accelerometer matrix scales |a| to it.
inline constexpr double kStandardGravity = 9.80665;

}  // namespace quatd::calibration
