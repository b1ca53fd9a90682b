// SPDX-License-Identifier: MIT
// Conversions between quaternions and the other rotation representations. Each one is
// written for the whole rotation group: series near zero angle, and pivoting that never
// divides by a component that can vanish (the classic w-division matrix→quaternion formula
// fails for half turns).
#include "quatd/fusion/quaternion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace quatd::fusion {
namespace {

// Below this angle² the Taylor series of sin(θ/2)/θ is exact to double precision
// (the next term is θ⁶/322560 relative).
constexpr double kSmallAngleSq = 1e-6;

}  // namespace

Quaternion from_axis_angle(const Vec3& axis, double angle_rad) noexcept {
  const double n = norm(axis);
  if (!(n > 0.0)) return Quaternion::identity();
  return from_rotation_vector(axis * (angle_rad / n));
}

AxisAngle to_axis_angle(const Quaternion& q) noexcept {
  const Vec3 r = to_rotation_vector(q);
  const double angle = norm(r);
  if (!(angle > 0.0)) return {};
  return {r / angle, angle};
}

Quaternion from_rotation_vector(const Vec3& r) noexcept {
  const double theta_sq = squared_norm(r);
  double half_sinc = 0.0;  // sin(θ/2) / θ
  double c = 0.0;          // cos(θ/2)
  if (theta_sq < kSmallAngleSq) {
    half_sinc = 0.5 - theta_sq / 48.0 + theta_sq * theta_sq / 3840.0;
    c = 1.0 - theta_sq / 8.0 + theta_sq * theta_sq / 384.0;
  } else {
    const double theta = std::sqrt(theta_sq);
    half_sinc = std::sin(0.5 * theta) / theta;
    c = std::cos(0.5 * theta);
  }
  return {c, r.x * half_sinc, r.y * half_sinc, r.z * half_sinc};
}

Vec3 to_rotation_vector(const Quaternion& q_in) noexcept {
  const Quaternion q = canonical(q_in);
  const Vec3 v = q.vec();
  const double s = norm(v);
  if (s == 0.0) return {};
  // θ = 2 atan2(s, w); r = θ v / s. atan2 keeps full precision near 0 and near π.
  double scale = 0.0;
  if (s < 1e-8 * std::abs(q.w)) {
    const double ratio = s / q.w;
    scale = 2.0 / q.w * (1.0 - ratio * ratio / 3.0);
  } else {
    scale = 2.0 * std::atan2(s, q.w) / s;
  }
  return v * scale;
}

Mat3 to_matrix(const Quaternion& q_in) noexcept {
  const Quaternion q = normalized(q_in);
  const double xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
  const double xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
  const double wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
  return Mat3::from_rows({1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)},
                         {2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)},
                         {2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)});
}

Quaternion from_matrix(const Mat3& r) noexcept {
  // 4w² = 1 + tr, 4x² = 1 + r00 − r11 − r22, …; take the largest, divide by it.
  const double tr = trace(r);
  const double d0 = r(0, 0), d1 = r(1, 1), d2 = r(2, 2);
  Quaternion q;
  if (tr >= d0 && tr >= d1 && tr >= d2) {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + tr));  // 4w
    q = {0.25 * s, (r(2, 1) - r(1, 2)) / s, (r(0, 2) - r(2, 0)) / s, (r(1, 0) - r(0, 1)) / s};
  } else if (d0 >= d1 && d0 >= d2) {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + d0 - d1 - d2));  // 4x
    q = {(r(2, 1) - r(1, 2)) / s, 0.25 * s, (r(0, 1) + r(1, 0)) / s, (r(0, 2) + r(2, 0)) / s};
  } else if (d1 >= d2) {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 - d0 + d1 - d2));  // 4y
    q = {(r(0, 2) - r(2, 0)) / s, (r(0, 1) + r(1, 0)) / s, 0.25 * s, (r(1, 2) + r(2, 1)) / s};
  } else {
    const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 - d0 - d1 + d2));  // 4z
    q = {(r(1, 0) - r(0, 1)) / s, (r(0, 2) + r(2, 0)) / s, (r(1, 2) + r(2, 1)) / s, 0.25 * s};
  }
  return canonical(normalized(q));
}

Quaternion from_euler(const EulerZYX& e) noexcept {
  const Quaternion qz = from_rotation_vector({0.0, 0.0, e.yaw});
  const Quaternion qy = from_rotation_vector({0.0, e.pitch, 0.0});
  const Quaternion qx = from_rotation_vector({e.roll, 0.0, 0.0});
  return qz * qy * qx;
}

EulerZYX to_euler(const Quaternion& q) noexcept {
  const Mat3 r = to_matrix(q);
  // R = Rz Ry Rx has r20 = −sin(pitch), r00 = cos p cos y, r10 = cos p sin y,
  // r21 = cos p sin r, r22 = cos p cos r. atan2 keeps pitch accurate near ±90°, where
  // asin(−r20) loses half the digits.
  const double cos_pitch = std::hypot(r(0, 0), r(1, 0));
  EulerZYX e;
  e.pitch = std::atan2(-r(2, 0), cos_pitch);
  if (cos_pitch < 1e-9) {
    // Gimbal lock: with roll := 0, r01 = −sin(yaw) and r11 = cos(yaw) for either sign of pitch.
    e.roll = 0.0;
    e.yaw = std::atan2(-r(0, 1), r(1, 1));
  } else {
    e.yaw = std::atan2(r(1, 0), r(0, 0));
    e.roll = std::atan2(r(2, 1), r(2, 2));
  }
  return e;
}

Quaternion from_two_vectors(const Vec3& from, const Vec3& to) noexcept {
  const Vec3 a = normalized(from);
  const Vec3 b = normalized(to);
  const double c = dot(a, b);
  const Vec3 v = cross(a, b);
  if (c > -0.5) {
    // (1 + a·b, a × b) is the half-angle quaternion scaled by 2 cos(θ/2); no cancellation
    // while the angle is below 120°.
    return normalized(Quaternion{1.0 + c, v.x, v.y, v.z});
  }
  // Near antiparallel 1 + a·b cancels; take the angle from atan2 and an axis made exactly
  // perpendicular to a (rounding in a × b would tilt it toward a by up to 1e-16/|a × b|).
  Vec3 axis = v - dot(v, a) * a;
  const double s = norm(axis);
  // Below about 1e-154 the squares inside norm() are subnormal and the computed length has
  // lost bits, so axis / s would not be unit (found by filter_fuzz: an accelerometer sample
  // (1e-308, 2e-159, -25.7) gave |q| = 1.00003). An axis that small is antiparallel to within
  // 1e-150 rad anyway.
  if (s < 1e-150) {
    const Vec3 helper = std::abs(a.x) < 0.9 ? Vec3{1.0, 0.0, 0.0} : Vec3{0.0, 1.0, 0.0};
    axis = normalized(cross(a, helper));
  } else {
    axis = axis / s;
  }
  const double half = 0.5 * std::atan2(norm(v), c);
  const double sh = std::sin(half);
  return {std::cos(half), axis.x * sh, axis.y * sh, axis.z * sh};
}

double angle_between(const Quaternion& a, const Quaternion& b) noexcept {
  const Quaternion d = conjugate(a) * b;
  return 2.0 * std::atan2(norm(d.vec()), std::abs(d.w));
}

Quaternion nlerp(const Quaternion& a, const Quaternion& b_in, double t) noexcept {
  const Quaternion b = dot(a, b_in) < 0.0 ? -b_in : b_in;
  return normalized(a * (1.0 - t) + b * t);
}

Quaternion slerp(const Quaternion& a, const Quaternion& b, double t) noexcept {
  // to_rotation_vector takes the canonical (shortest) representative of a* ⊗ b.
  const Vec3 r = to_rotation_vector(conjugate(a) * b);
  return normalized(a * from_rotation_vector(r * t));
}

}  // namespace quatd::fusion
