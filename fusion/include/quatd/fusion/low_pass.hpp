// SPDX-License-Identifier: MIT
// Low-pass filters for 3-vectors: a second-order Butterworth (for the accelerometer in the
// almost-inertial frame) and a first-order exponential one (for rest detection). Coefficients
// are values computed once per sample period; the filter states are plain comparable structs.
#pragma once

#include "quatd/fusion/vec3.hpp"

namespace quatd::fusion {

/// Second-order Butterworth low-pass, discretised with the pre-warped bilinear transform.
/// Direct form II transposed: y = b0 x + z1; z1' = b1 x − a1 y + z2; z2' = b2 x − a2 y.
struct ButterworthCoefficients {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;  ///< numerator (b1 = 2 b0, b2 = b0)
  double a1 = 0.0, a2 = 0.0;            ///< denominator, a0 = 1
};

/// Coefficients for time constant `tau_s` (cut-off f_c = √2 / (2π τ), the convention of
/// Laidig & Seel 2023) at sample period `dt_s`. tau_s ≤ 0 gives a pass-through.
ButterworthCoefficients butterworth_coefficients(double tau_s, double dt_s) noexcept;

/// The two delay states of a Butterworth filter on each of three channels.
struct Butterworth3 {
  Vec3 z1;
  Vec3 z2;

  /// Filters one sample and returns the output.
  constexpr Vec3 step(const ButterworthCoefficients& c, const Vec3& x) noexcept {
    const Vec3 y = c.b0 * x + z1;
    z1 = c.b1 * x - c.a1 * y + z2;
    z2 = c.b2 * x - c.a2 * y;
    return y;
  }
  /// Puts the filter in the steady state of a constant input `v` (its output is then `v`).
  constexpr void settle(const ButterworthCoefficients& c, const Vec3& v) noexcept {
    z1 = (1.0 - c.b0) * v;
    z2 = (c.b2 - c.a2) * v;
  }
  friend constexpr bool operator==(const Butterworth3&, const Butterworth3&) = default;
};

/// The gain α of y += α (x − y) that gives time constant `tau_s` at period `dt_s`
/// (α = 1 − e^(−dt/τ); 1 for tau_s ≤ 0).
double exponential_gain(double tau_s, double dt_s) noexcept;

}  // namespace quatd::fusion
