// SPDX-License-Identifier: MIT
// The ellipsoid fit and the sphere coverage on point sets whose answer is known exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "quatd/calibration/ellipsoid_fit.hpp"
#include "quatd/calibration/sphere_coverage.hpp"

namespace quatd::calibration {
namespace {

using fusion::Mat3;
using fusion::Vec3;

std::vector<Vec3> fibonacci(std::size_t n) {
  std::vector<Vec3> u;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * static_cast<double>(i) + 1.0) / static_cast<double>(n);
    const double r = std::sqrt(1.0 - z * z);
    u.push_back({r * std::cos(golden * static_cast<double>(i)),
                 r * std::sin(golden * static_cast<double>(i)), z});
  }
  return u;
}

// A = the distortion (x = A u + c for unit u); the fit's S must be A⁻¹ when A is symmetric.
const Mat3 kA = Mat3::from_rows({40.0, 3.0, -2.0}, {3.0, 55.0, 4.0}, {-2.0, 4.0, 47.0});
const Vec3 kCenter{20.0, -15.0, 31.0};

double max_abs_diff(const Mat3& a, const Mat3& b) {
  double d = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      d = std::max(d, std::abs(a(i, j) - b(i, j)));
  return d;
}

TEST(EllipsoidFit, RecoversAnExactSymmetricEllipsoid) {
  std::vector<Vec3> x;
  for (const Vec3& u : fibonacci(300))
    x.push_back(kA * u + kCenter);
  const auto fit = fit_ellipsoid(x, {}, EllipsoidShape::kSymmetric, false);
  ASSERT_TRUE(fit);
  EXPECT_NEAR(fit->center.x, kCenter.x, 1e-8);
  EXPECT_NEAR(fit->center.y, kCenter.y, 1e-8);
  EXPECT_NEAR(fit->center.z, kCenter.z, 1e-8);
  // S·A = I.
  EXPECT_LT(max_abs_diff(fit->matrix * kA, Mat3::identity()), 1e-9);
  EXPECT_LT(fit->rms_residual, 1e-10);
}

TEST(EllipsoidFit, GeometricRefinementRemovesTheAlgebraicBiasOfACap) {
  // Noisy points from a third of the sphere only: the algebraic fit alone is pulled off; the
  // geometric refinement brings the centre back to within the noise.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Vec3> x;
  for (const Vec3& u : fibonacci(6000)) {
    if (u.z < -0.3) continue;
    x.push_back(kA * u + kCenter + Vec3{noise(rng), noise(rng), noise(rng)});
  }
  const auto fit = fit_ellipsoid(x, {}, EllipsoidShape::kSymmetric, false);
  ASSERT_TRUE(fit);
  EXPECT_LT(fusion::norm(fit->center - kCenter), 0.3);
  EXPECT_LT(max_abs_diff(fit->matrix * kA, Mat3::identity()), 0.01);
  EXPECT_GT(fit->iterations, 0u);
}

TEST(EllipsoidFit, PointsOnOnePlaneAreNoEllipsoid) {
  std::vector<Vec3> x;
  for (int i = 0; i < 100; ++i) {
    const double a = 2.0 * std::numbers::pi * i / 100.0;
    x.push_back({30.0 * std::cos(a), 30.0 * std::sin(a), 5.0});
  }
  EXPECT_FALSE(fit_ellipsoid(x, {}, EllipsoidShape::kSymmetric, false));
  EXPECT_FALSE(fit_ellipsoid(x, {}, EllipsoidShape::kDiagonal, false));
}

TEST(EllipsoidFit, RejectsNonFinitePointsAndTooFew) {
  std::vector<Vec3> x;
  for (const Vec3& u : fibonacci(50))
    x.push_back(kA * u + kCenter);
  x[10].y = std::nan("");
  EXPECT_FALSE(fit_ellipsoid(x, {}, EllipsoidShape::kSymmetric, false));
  x.resize(8);
  EXPECT_FALSE(fit_ellipsoid(x, {}, EllipsoidShape::kSymmetric, false));
}

TEST(EllipsoidFit, DiagonalShapeFitsSixFaces) {
  // The classic 6-position procedure: one point per face (x, y, z up and down).
  const Vec3 scale{9.9, 9.7, 9.85};
  const Vec3 off{0.3, -0.2, 0.25};
  std::vector<Vec3> x;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {1.0, -1.0}) {
      Vec3 u;
      (axis == 0 ? u.x : axis == 1 ? u.y : u.z) = sign;
      x.push_back(Vec3{u.x * scale.x, u.y * scale.y, u.z * scale.z} + off);
    }
  }
  const auto fit = fit_ellipsoid(x, {}, EllipsoidShape::kDiagonal, false);
  ASSERT_TRUE(fit);
  EXPECT_NEAR(fit->center.x, off.x, 1e-9);
  EXPECT_NEAR(fit->center.z, off.z, 1e-9);
  EXPECT_NEAR(fit->matrix(1, 1), 1.0 / scale.y, 1e-9);
  EXPECT_EQ(fit->matrix(0, 1), 0.0);
}

TEST(SphereCoverage, CountsCellsAndNamesTheMissingAxis) {
  SphereCoverage all;
  for (const Vec3& u : fibonacci(5000))
    all.add(u * 3.0);
  EXPECT_EQ(all.occupied(), all.cells());
  EXPECT_GT(all.spread(), 0.95);
  EXPECT_LT(all.imbalance(), 0.05);

  SphereCoverage ring;  // turned about z only: x and y directions, never z
  for (int i = 0; i < 360; ++i) {
    const double a = i * std::numbers::pi / 180.0;
    ring.add({std::cos(a), std::sin(a), 0.0});
  }
  EXPECT_LT(ring.fraction(), 0.3);
  EXPECT_LT(ring.spread(), 0.05);
  EXPECT_EQ(ring.missing_axis().substr(1), "z");

  SphereCoverage none;
  none.add({0, 0, 0});
  EXPECT_EQ(none.occupied(), 0u);
  EXPECT_EQ(none.bar(10), "[..........]   0 %");
}

}  // namespace
}  // namespace quatd::calibration
