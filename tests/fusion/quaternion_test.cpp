// SPDX-License-Identifier: MIT
// Quaternion algebra checked against facts that do not depend on the implementation:
// Hamilton's rules, the matrix product, and the sandwich product q v q*.
#include "quatd/fusion/quaternion.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "random_rotations.hpp"

namespace quatd::fusion {
namespace {

using testing::quaternion_distance;
using testing::RandomRotations;

constexpr Quaternion kI{0, 1, 0, 0};
constexpr Quaternion kJ{0, 0, 1, 0};
constexpr Quaternion kK{0, 0, 0, 1};
constexpr Quaternion kMinusOne{-1, 0, 0, 0};

void expect_quat_near(const Quaternion& a, const Quaternion& b, double tol) {
  EXPECT_NEAR(a.w, b.w, tol);
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

void expect_vec_near(const Vec3& a, const Vec3& b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

TEST(QuaternionAlgebra, IjIsK) {
  EXPECT_EQ(kI * kJ, kK);
  EXPECT_EQ(kJ * kK, kI);
  EXPECT_EQ(kK * kI, kJ);
}

TEST(QuaternionAlgebra, JiIsMinusK) {
  EXPECT_EQ(kJ * kI, -kK);
  EXPECT_EQ(kK * kJ, -kI);
  EXPECT_EQ(kI * kK, -kJ);
}

TEST(QuaternionAlgebra, SquaresAndIjkAreMinusOne) {
  EXPECT_EQ(kI * kI, kMinusOne);
  EXPECT_EQ(kJ * kJ, kMinusOne);
  EXPECT_EQ(kK * kK, kMinusOne);
  EXPECT_EQ(kI * kJ * kK, kMinusOne);
}

TEST(QuaternionAlgebra, ProductIsAssociativeAndNormMultiplies) {
  RandomRotations r;
  for (int n = 0; n < 1000; ++n) {
    const Quaternion a = r.rotation() * 1.7, b = r.rotation() * 0.3, c = r.rotation();
    expect_quat_near((a * b) * c, a * (b * c), 1e-14);
    EXPECT_NEAR(norm(a * b), norm(a) * norm(b), 1e-14);
  }
}

TEST(QuaternionAlgebra, ConjugateOfProductReversesOrder) {
  RandomRotations r;
  for (int n = 0; n < 1000; ++n) {
    const Quaternion a = r.rotation(), b = r.rotation();
    expect_quat_near(conjugate(a * b), conjugate(b) * conjugate(a), 1e-15);
  }
}

TEST(QuaternionAlgebra, InverseGivesIdentityForNonUnitQuaternions) {
  RandomRotations r;
  for (int n = 0; n < 1000; ++n) {
    const Quaternion a = r.rotation() * r.uniform(0.1, 10.0);
    expect_quat_near(a * inverse(a), Quaternion::identity(), 1e-14);
    expect_quat_near(inverse(a) * a, Quaternion::identity(), 1e-14);
  }
}

TEST(QuaternionAlgebra, NormalizedHasUnitNormAndZeroBecomesIdentity) {
  EXPECT_DOUBLE_EQ(norm(normalized(Quaternion{3, 4, 0, 12})), 1.0);
  EXPECT_EQ(normalized(Quaternion{0, 0, 0, 0}), Quaternion::identity());
  EXPECT_EQ(canonical(Quaternion{-0.5, 0.5, 0.5, 0.5}), (Quaternion{0.5, -0.5, -0.5, -0.5}));
}

TEST(QuaternionRotation, CheapRotateEqualsSandwichProduct) {
  RandomRotations r;
  for (int n = 0; n < 10000; ++n) {
    const Quaternion q = r.rotation();
    const Vec3 v = r.vector(10.0);
    const Quaternion sandwich = q * Quaternion::pure(v) * conjugate(q);
    EXPECT_NEAR(sandwich.w, 0.0, 1e-13);
    expect_vec_near(rotate(q, v), sandwich.vec(), 1e-13);
  }
}

TEST(QuaternionRotation, KnownRotationsByHand) {
  const double h = std::numbers::sqrt2 / 2.0;
  // 90° about z takes east to north and north to west.
  const Quaternion z90{h, 0, 0, h};
  expect_vec_near(rotate(z90, {1, 0, 0}), {0, 1, 0}, 1e-15);
  expect_vec_near(rotate(z90, {0, 1, 0}), {-1, 0, 0}, 1e-15);
  // 90° about x takes y to z.
  const Quaternion x90{h, h, 0, 0};
  expect_vec_near(rotate(x90, {0, 1, 0}), {0, 0, 1}, 1e-15);
  // 90° about y takes z to x.
  const Quaternion y90{h, 0, h, 0};
  expect_vec_near(rotate(y90, {0, 0, 1}), {1, 0, 0}, 1e-15);
  // 120° about (1,1,1) cycles the axes x → y → z → x.
  const Quaternion c = from_axis_angle({1, 1, 1}, 2.0 * std::numbers::pi / 3.0);
  expect_vec_near(rotate(c, {1, 0, 0}), {0, 1, 0}, 1e-15);
  expect_vec_near(rotate(c, {0, 1, 0}), {0, 0, 1}, 1e-15);
  expect_quat_near(c, {0.5, 0.5, 0.5, 0.5}, 1e-15);
}

TEST(QuaternionRotation, CompositionAppliesRightFactorFirst) {
  RandomRotations r;
  for (int n = 0; n < 1000; ++n) {
    const Quaternion a = r.rotation(), b = r.rotation();
    const Vec3 v = r.vector();
    expect_vec_near(rotate(b * a, v), rotate(b, rotate(a, v)), 1e-14);
  }
}

TEST(QuaternionRotation, MinusQIsTheSameRotation) {
  RandomRotations r;
  for (int n = 0; n < 100; ++n) {
    const Quaternion q = r.rotation();
    const Vec3 v = r.vector();
    expect_vec_near(rotate(q, v), rotate(-q, v), 1e-15);
  }
}

TEST(GyroIntegration, ConstantRateOverAMillionStepsLandsOnTheAnalyticAngle) {
  // 1 rad/s about a skew axis for 10⁶ steps of 1 ms: 1000 rad, i.e. 159.15 turns.
  const Vec3 axis = normalized(Vec3{0.3, -0.5, 0.81});
  const Vec3 omega = axis * 1.0;
  const double dt = 1e-3;
  Quaternion q;
  double max_norm_error = 0.0;
  for (int n = 0; n < 1'000'000; ++n) {
    q = integrate(q, omega, dt);
    max_norm_error = std::max(max_norm_error, std::abs(norm(q) - 1.0));
  }
  const Quaternion expected = from_axis_angle(axis, 1000.0);
  EXPECT_LT(quaternion_distance(q, expected), 1e-9);
  EXPECT_LT(max_norm_error, 4e-16);
}

TEST(GyroIntegration, StepIsExactForAnyStepSize) {
  // The exponential step is exact for constant ω: one big step equals many small ones.
  const Vec3 omega{0.7, -2.0, 0.4};
  Quaternion fine;
  for (int n = 0; n < 1000; ++n)
    fine = integrate(fine, omega, 0.001);
  const Quaternion coarse = integrate(Quaternion::identity(), omega, 1.0);
  EXPECT_LT(quaternion_distance(fine, coarse), 1e-13);
}

TEST(GyroIntegration, BodyRateEntersOnTheRight) {
  // Turned 90° about earth z first, a body-x rate then turns about the body x axis, which
  // now lies along earth y: q = Rz(90°) ⊗ Rx(90°) takes body z to −y and then to +x.
  const Quaternion start = from_axis_angle({0, 0, 1}, std::numbers::pi / 2);
  const Quaternion q = integrate(start, {std::numbers::pi / 2, 0, 0}, 1.0);
  expect_vec_near(rotate(q, {0, 0, 1}), {1, 0, 0}, 1e-15);
  expect_vec_near(rotate(q, {1, 0, 0}), {0, 1, 0}, 1e-15);
}

}  // namespace
}  // namespace quatd::fusion
