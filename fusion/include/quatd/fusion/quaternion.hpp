// SPDX-License-Identifier: MIT
// Quaternion: Hamilton convention (i·j = k), stored (w, x, y, z).
//
// An orientation q rotates sensor-frame vectors into the earth frame:
//   v_E = q ⊗ (0, v_S) ⊗ q*            (docs/conventions.md)
// so composing "a then b" (a: S→B, b: B→E) is b ⊗ a, and the gyro (body rates, sensor frame)
// enters on the right: q̇ = ½ q ⊗ (0, ω).
#pragma once

#include <cmath>

#include "quatd/fusion/mat3.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::fusion {

struct Quaternion {
  double w = 1.0;
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;

  static constexpr Quaternion identity() noexcept { return {}; }
  /// The pure quaternion (0, v).
  static constexpr Quaternion pure(const Vec3& v) noexcept { return {0.0, v.x, v.y, v.z}; }

  constexpr Vec3 vec() const noexcept { return {x, y, z}; }
  friend constexpr bool operator==(const Quaternion&, const Quaternion&) = default;
};

/// Hamilton product: (w1, v1)(w2, v2) = (w1 w2 − v1·v2, w1 v2 + w2 v1 + v1 × v2).
constexpr Quaternion operator*(const Quaternion& a, const Quaternion& b) noexcept {
  return {
      a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
      a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
constexpr Quaternion operator+(const Quaternion& a, const Quaternion& b) noexcept {
  return {a.w + b.w, a.x + b.x, a.y + b.y, a.z + b.z};
}
constexpr Quaternion operator-(const Quaternion& a, const Quaternion& b) noexcept {
  return {a.w - b.w, a.x - b.x, a.y - b.y, a.z - b.z};
}
constexpr Quaternion operator-(const Quaternion& a) noexcept {
  return {-a.w, -a.x, -a.y, -a.z};
}
constexpr Quaternion operator*(const Quaternion& a, double s) noexcept {
  return {a.w * s, a.x * s, a.y * s, a.z * s};
}
constexpr Quaternion operator*(double s, const Quaternion& a) noexcept {
  return a * s;
}

constexpr double dot(const Quaternion& a, const Quaternion& b) noexcept {
  return a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
}
constexpr Quaternion conjugate(const Quaternion& q) noexcept {
  return {q.w, -q.x, -q.y, -q.z};
}
constexpr double squared_norm(const Quaternion& q) noexcept {
  return dot(q, q);
}
inline double norm(const Quaternion& q) noexcept {
  return std::sqrt(dot(q, q));
}
/// q⁻¹ = q* / |q|²; for a unit quaternion it is the conjugate.
constexpr Quaternion inverse(const Quaternion& q) noexcept {
  return conjugate(q) * (1.0 / squared_norm(q));
}
/// q / |q|; a zero quaternion becomes the identity rather than NaN.
inline Quaternion normalized(const Quaternion& q) noexcept {
  const double n = norm(q);
  return n > 0.0 ? q * (1.0 / n) : Quaternion::identity();
}
/// The representative with w ≥ 0 (q and −q are the same rotation).
constexpr Quaternion canonical(const Quaternion& q) noexcept {
  return q.w < 0.0 ? -q : q;
}

inline bool is_finite(const Quaternion& q) noexcept {
  return std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z);
}

/// q ⊗ (0, v) ⊗ q* for a unit q, as v + 2w(u × v) + 2u × (u × v) with u = vec(q):
/// 15 multiplications instead of the 32 of two full products.
constexpr Vec3 rotate(const Quaternion& q, const Vec3& v) noexcept {
  const Vec3 u = q.vec();
  const Vec3 t = 2.0 * cross(u, v);
  return v + q.w * t + cross(u, t);
}

/// The rotation by `angle_rad` about `axis` (need not be unit; zero axis gives identity).
Quaternion from_axis_angle(const Vec3& axis, double angle_rad) noexcept;

struct AxisAngle {
  Vec3 axis{1.0, 0.0, 0.0};  ///< unit; (1, 0, 0) for the identity, where any axis would do
  double angle_rad = 0.0;    ///< in [0, π]
};
AxisAngle to_axis_angle(const Quaternion& q) noexcept;

/// exp map: the rotation vector r (axis · angle, rad) to (cos(|r|/2), sin(|r|/2) r/|r|),
/// with a series near zero so that tiny rotations keep full relative precision.
Quaternion from_rotation_vector(const Vec3& r) noexcept;
/// log map, the inverse of from_rotation_vector on the shortest rotation: |result| ≤ π.
Vec3 to_rotation_vector(const Quaternion& q) noexcept;

/// The matrix of q: v_E = R v_S. q need not be unit (it is normalised on the way).
Mat3 to_matrix(const Quaternion& q) noexcept;
/// Shepperd's method: pivots on the largest of w², x², y², z², so it is exact for every
/// rotation, including the 180° ones where w = 0. Returns the canonical (w ≥ 0) quaternion.
Quaternion from_matrix(const Mat3& r) noexcept;

/// Intrinsic Z-Y-X angles: R = Rz(yaw) · Ry(pitch) · Rx(roll). Radians; yaw and roll in
/// (−π, π], pitch in [−π/2, π/2].
struct EulerZYX {
  double yaw = 0.0;
  double pitch = 0.0;
  double roll = 0.0;
};
Quaternion from_euler(const EulerZYX& e) noexcept;
/// At pitch = ±90° (gimbal lock: cos(pitch) < 1e-9) only yaw − roll (pitch +90°) or
/// yaw + roll (pitch −90°) is defined; roll is then reported as 0 and yaw carries the whole
/// rotation about the vertical, so from_euler(to_euler(q)) is still q.
EulerZYX to_euler(const Quaternion& q) noexcept;

/// The shortest rotation taking direction `from` to direction `to` (neither need be unit).
/// For antiparallel vectors it is a half turn about an axis perpendicular to `from`.
Quaternion from_two_vectors(const Vec3& from, const Vec3& to) noexcept;

/// The angle of the rotation between two orientations, in [0, π].
double angle_between(const Quaternion& a, const Quaternion& b) noexcept;

/// Normalised linear interpolation on the shorter arc (t = 0 → a, t = 1 → b).
Quaternion nlerp(const Quaternion& a, const Quaternion& b, double t) noexcept;
/// Spherical linear interpolation on the shorter arc: a ⊗ exp(t · log(a* ⊗ b)), which stays
/// accurate when a ≈ b (series in the exp/log maps) and when a ≈ −b (same rotation).
Quaternion slerp(const Quaternion& a, const Quaternion& b, double t) noexcept;

/// One exact gyro step for constant body rate ω (rad/s) over dt (s): q ⊗ exp(½ ω dt),
/// renormalised so that |q| stays 1 to machine precision over any number of steps.
inline Quaternion integrate(const Quaternion& q, const Vec3& omega, double dt) noexcept {
  return normalized(q * from_rotation_vector(omega * dt));
}

}  // namespace quatd::fusion
