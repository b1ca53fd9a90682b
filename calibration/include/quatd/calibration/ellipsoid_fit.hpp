// SPDX-License-Identifier: MIT
// Ellipsoid fit: the centre c and the symmetric positive-definite matrix S for which
// |S · (x − c)| ≈ 1 over a set of weighted points (docs/calibration.md derives it).
#pragma once

#include <cstddef>
#include <optional>
#include <span>

#include "quatd/fusion/mat3.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::calibration {

/// Which matrices S may be: kDiagonal (3 scales, for few orientations, e.g. the 6-position
/// procedure) or kSymmetric (scales and cross-axis terms; 9 unknowns with the centre).
enum class EllipsoidShape { kDiagonal, kSymmetric };

struct EllipsoidFit {
  fusion::Vec3 center;
  fusion::Mat3 matrix;      ///< symmetric positive definite
  double rms_residual = 0;  ///< weighted RMS of |S(x − c)| − 1 (a fraction of the radius)
  unsigned iterations = 0;  ///< Levenberg–Marquardt steps taken
};

/// Algebraic least-squares quadric first (linear), then Levenberg–Marquardt on the geometric
/// residual |S(x − c)| − 1. `weights` is empty (all 1) or one non-negative weight per point.
/// When `robust`, the refinement down-weights outliers (Huber, at 2.5 robust standard
/// deviations). nullopt when the points do not determine an ellipsoid (too few, all on a plane
/// or a line, or the quadric is not an ellipsoid).
std::optional<EllipsoidFit> fit_ellipsoid(std::span<const fusion::Vec3> points,
                                          std::span<const double> weights, EllipsoidShape shape,
                                          bool robust);

/// Symmetric positive-definite square root and checks, for callers that build matrices.
[[nodiscard]] bool is_symmetric(const fusion::Mat3& m, double tolerance) noexcept;
[[nodiscard]] bool is_positive_definite(const fusion::Mat3& m) noexcept;

}  // namespace quatd::calibration
