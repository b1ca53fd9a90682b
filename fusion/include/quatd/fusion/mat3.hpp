// SPDX-License-Identifier: MIT
// Mat3: a row-major 3×3 matrix (rotation matrices, calibration corrections).
#pragma once

#include <array>

#include "quatd/fusion/vec3.hpp"

namespace quatd::fusion {

/// Row-major: m[r][c]. As a rotation, v_E = R · v_S (docs/conventions.md).
struct Mat3 {
  std::array<std::array<double, 3>, 3> m{{{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}}};

  static constexpr Mat3 identity() noexcept { return Mat3{}; }
  static constexpr Mat3 zero() noexcept { return Mat3{{{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}}}; }
  static constexpr Mat3 from_rows(const Vec3& r0, const Vec3& r1, const Vec3& r2) noexcept {
    return Mat3{{{{r0.x, r0.y, r0.z}, {r1.x, r1.y, r1.z}, {r2.x, r2.y, r2.z}}}};
  }
  static constexpr Mat3 diagonal(const Vec3& d) noexcept {
    return Mat3{{{{d.x, 0, 0}, {0, d.y, 0}, {0, 0, d.z}}}};
  }

  constexpr double operator()(int r, int c) const noexcept { return m[r][c]; }
  constexpr double& operator()(int r, int c) noexcept { return m[r][c]; }
  constexpr Vec3 row(int r) const noexcept { return {m[r][0], m[r][1], m[r][2]}; }
  constexpr Vec3 col(int c) const noexcept { return {m[0][c], m[1][c], m[2][c]}; }

  friend constexpr bool operator==(const Mat3&, const Mat3&) = default;
};

constexpr Vec3 operator*(const Mat3& a, const Vec3& v) noexcept {
  return {dot(a.row(0), v), dot(a.row(1), v), dot(a.row(2), v)};
}

constexpr Mat3 operator*(const Mat3& a, const Mat3& b) noexcept {
  Mat3 r = Mat3::zero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double s = 0.0;
      for (int k = 0; k < 3; ++k)
        s += a.m[i][k] * b.m[k][j];
      r.m[i][j] = s;
    }
  }
  return r;
}

constexpr Mat3 transpose(const Mat3& a) noexcept {
  return Mat3::from_rows(a.col(0), a.col(1), a.col(2));
}

constexpr double determinant(const Mat3& a) noexcept {
  return dot(a.row(0), cross(a.row(1), a.row(2)));
}

constexpr double trace(const Mat3& a) noexcept {
  return a.m[0][0] + a.m[1][1] + a.m[2][2];
}

}  // namespace quatd::fusion
