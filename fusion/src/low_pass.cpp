// SPDX-License-Identifier: MIT
// Low-pass coefficient design. Only called when the sample period changes, so the trig here
// stays out of the per-sample path.
#include "quatd/fusion/low_pass.hpp"

#include <cmath>
#include <numbers>

namespace quatd::fusion {

ButterworthCoefficients butterworth_coefficients(double tau_s, double dt_s) noexcept {
  if (!(tau_s > 0.0) || !(dt_s > 0.0)) return {};
  const double fc_hz = std::numbers::sqrt2 / (2.0 * std::numbers::pi * tau_s);
  const double k = std::tan(std::numbers::pi * fc_hz * dt_s);
  const double k2 = k * k;
  const double n = 1.0 / (1.0 + std::numbers::sqrt2 * k + k2);
  ButterworthCoefficients c;
  c.b0 = k2 * n;
  c.b1 = 2.0 * c.b0;
  c.b2 = c.b0;
  c.a1 = 2.0 * (k2 - 1.0) * n;
  c.a2 = (1.0 - std::numbers::sqrt2 * k + k2) * n;
  return c;
}

double exponential_gain(double tau_s, double dt_s) noexcept {
  if (!(tau_s > 0.0)) return 1.0;
  return -std::expm1(-dt_s / tau_s);
}

}  // namespace quatd::fusion
