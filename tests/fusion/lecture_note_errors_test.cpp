// SPDX-License-Identifier: MIT
// Formulas that circulate wrong in lecture notes. Each check is written once as a predicate,
// then applied to quatd's implementation (must pass) and to the wrong formula (must fail), so
// the suite is shown to catch the mistake rather than assumed to.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "quatd/fusion/mat3.hpp"
#include "quatd/fusion/quaternion.hpp"
#include "random_rotations.hpp"

namespace quatd::fusion {
namespace {

using testing::quaternion_distance;
using testing::RandomRotations;

using Product = std::function<Quaternion(const Quaternion&, const Quaternion&)>;
using ToMatrix = std::function<Mat3(const Quaternion&)>;
using FromMatrix = std::function<Quaternion(const Mat3&)>;

// Composition must agree with applying the rotations one after the other.
bool product_composes_rotations(const Product& mul) {
  RandomRotations r(7);
  for (int n = 0; n < 200; ++n) {
    const Quaternion a = r.rotation(), b = r.rotation();
    const Vec3 v = r.vector();
    const Vec3 lhs = rotate(mul(a, b), v);
    const Vec3 rhs = rotate(a, rotate(b, v));
    if (norm(lhs - rhs) > 1e-12) return false;
  }
  return true;
}

// a b − b a = 2 (0, u_a × u_b): the commutator is a pure vector, not −2ab.
bool commutator_is_twice_the_cross_product(const Product& mul) {
  RandomRotations r(8);
  for (int n = 0; n < 200; ++n) {
    const Quaternion a = r.rotation(), b = r.rotation();
    const Quaternion c = mul(a, b) - mul(b, a);
    const Quaternion expected = Quaternion::pure(2.0 * cross(a.vec(), b.vec()));
    if (norm(c - expected) > 1e-12) return false;
  }
  return true;
}

bool matrix_rotates_like_quaternion(const ToMatrix& to_m) {
  RandomRotations r(9);
  for (int n = 0; n < 200; ++n) {
    const Quaternion q = r.rotation();
    const Vec3 v = r.vector();
    const Quaternion s = q * Quaternion::pure(v) * conjugate(q);
    if (norm(to_m(q) * v - s.vec()) > 1e-12) return false;
  }
  return true;
}

bool matrix_inverse_is_exact_for_half_turns(const FromMatrix& from_m) {
  RandomRotations r(10);
  for (int n = 0; n < 50; ++n) {
    const Quaternion q = from_axis_angle(r.vector(), std::numbers::pi);
    const Quaternion back = from_m(to_matrix(q));
    if (!is_finite(back) || quaternion_distance(back, q) > 1e-12) return false;
  }
  return true;
}

// --- the wrong formulas -------------------------------------------------------------------

// The cross term with the wrong sign: that is the product in the opposite order.
Quaternion product_with_cross_sign_error(const Quaternion& a, const Quaternion& b) {
  const Vec3 v = a.w * b.vec() + b.w * a.vec() - cross(a.vec(), b.vec());
  return {a.w * b.w - dot(a.vec(), b.vec()), v.x, v.y, v.z};
}

// "Quaternions anticommute": b a = −(a b).
Quaternion anticommuting_product(const Quaternion& a, const Quaternion& b) {
  // The claimed rule defines one order from the other: with the pair put in a fixed order
  // (by w), the "reversed" order is answered as minus the product in the fixed order.
  return a.w < b.w ? -(b * a) : a * b;
}

// The diagonal written as 1 − 2(x² + y²) in the first entry (a frequent misprint).
Mat3 matrix_with_misprinted_diagonal(const Quaternion& q) {
  Mat3 m = to_matrix(q);
  m(0, 0) = 1.0 - 2.0 * (q.x * q.x + q.y * q.y);
  return m;
}

// w = ½√(1 + tr R), then x, y, z divided by 4w: breaks down when w → 0.
Quaternion matrix_to_quaternion_dividing_by_w(const Mat3& r) {
  const double w = 0.5 * std::sqrt(std::max(0.0, 1.0 + trace(r)));
  return {w, (r(2, 1) - r(1, 2)) / (4 * w), (r(0, 2) - r(2, 0)) / (4 * w),
          (r(1, 0) - r(0, 1)) / (4 * w)};
}

const Product kProduct = [](const Quaternion& a, const Quaternion& b) { return a * b; };

TEST(LectureNoteErrors, ProductSignErrorIsCaught) {
  EXPECT_TRUE(product_composes_rotations(kProduct));
  EXPECT_FALSE(product_composes_rotations(product_with_cross_sign_error));
  EXPECT_TRUE(commutator_is_twice_the_cross_product(kProduct));
  EXPECT_FALSE(commutator_is_twice_the_cross_product(product_with_cross_sign_error));
}

TEST(LectureNoteErrors, ReversedProductIsNotMinusTheProduct) {
  EXPECT_TRUE(commutator_is_twice_the_cross_product(kProduct));
  EXPECT_FALSE(commutator_is_twice_the_cross_product(anticommuting_product));
  // And directly: for rotations about one axis the product commutes, b a = a b ≠ −a b.
  const Quaternion a = from_axis_angle({0, 0, 1}, 0.3), b = from_axis_angle({0, 0, 1}, 1.1);
  EXPECT_LT(norm(b * a - a * b), 1e-16);
  EXPECT_GT(norm(b * a + a * b), 1.0);
}

TEST(LectureNoteErrors, MisprintedMatrixDiagonalIsCaught) {
  EXPECT_TRUE(matrix_rotates_like_quaternion([](const Quaternion& q) { return to_matrix(q); }));
  EXPECT_FALSE(matrix_rotates_like_quaternion(matrix_with_misprinted_diagonal));
}

TEST(LectureNoteErrors, MatrixToQuaternionDividingByWIsCaught) {
  EXPECT_TRUE(matrix_inverse_is_exact_for_half_turns([](const Mat3& m) { return from_matrix(m); }));
  EXPECT_FALSE(matrix_inverse_is_exact_for_half_turns(matrix_to_quaternion_dividing_by_w));
}

}  // namespace
}  // namespace quatd::fusion
