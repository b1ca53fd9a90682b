// SPDX-License-Identifier: MIT
// The error-channel algebra of docs/uncertainty.md: a constant-gain filter's covariance is
// exact in Joseph form whatever the gain, so the filter's own (non-optimal) gains can be used.
#include "quatd/fusion/uncertainty.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace quatd::fusion {
namespace {

// √(−2 ln 0.05): the 95 % quantile of a Rayleigh distribution in units of σ.
constexpr double kRayleigh95 = 2.4477468306808161;
constexpr double kNormal95 = 1.959963984540054;

// NaN and negative values (rounding in the Joseph form) must not escape as a bound.
double clean_variance(double v) {
  return v >= 0.0 ? std::min(v, kHeadingVarianceCap) : (v < 0.0 ? 0.0 : kHeadingVarianceCap);
}

}  // namespace

std::array<double, 9> Uncertainty::covariance_enu() const noexcept {
  const double t = clean_variance(tilt_var_rad2);
  return {t, 0.0, 0.0, 0.0, t, 0.0, 0.0, 0.0, clean_variance(heading_var_rad2)};
}

double Uncertainty::incl95_rad() const noexcept {
  return kRayleigh95 * std::sqrt(clean_variance(tilt_var_rad2));
}

double Uncertainty::head95_rad() const noexcept {
  return kNormal95 * std::sqrt(clean_variance(heading_var_rad2));
}

ErrorChannel ErrorChannel::propagated(double t_s, double rate_psd, double bias_psd) const noexcept {
  // angle(t) = angle + ∫ bias + ∫ white rate noise; bias(t) = bias + ∫ white bias noise. The
  // bias walk's own contribution to the angle (t³/3) is kept: it is what makes a long
  // uncorrected run grow faster than linearly.
  ErrorChannel c;
  const double t2 = t_s * t_s;
  c.angle_var = std::min(
      angle_var + 2.0 * t_s * cross + t2 * bias_var + t_s * rate_psd + t2 * t_s * bias_psd / 3.0,
      kHeadingVarianceCap);
  c.cross = cross + t_s * bias_var + 0.5 * t2 * bias_psd;
  c.bias_var = bias_var + t_s * bias_psd;
  return c;
}

void ErrorChannel::correct(double k, double k_bias, double r) noexcept {
  const double a = 1.0 - k;
  const double p = angle_var;
  const double c = cross;
  angle_var = a * a * p + k * k * r;
  cross = a * (c - k_bias * p) + k * k_bias * r;
  bias_var = bias_var - 2.0 * k_bias * c + k_bias * k_bias * (p + r);
}

void ErrorChannel::learn_bias(double alpha, double r) noexcept {
  const double a = 1.0 - alpha;
  cross *= a;
  bias_var = a * a * bias_var + alpha * alpha * r;
}

double BoundCoverage::fraction_within() const noexcept {
  return count_ ? static_cast<double>(within_) / static_cast<double>(count_)
                : std::numeric_limits<double>::quiet_NaN();
}

double BoundCoverage::mean_bound() const noexcept {
  return count_ ? bound_sum_ / static_cast<double>(count_)
                : std::numeric_limits<double>::quiet_NaN();
}

double BoundCoverage::rms_error() const noexcept {
  return count_ ? std::sqrt(error_sq_sum_ / static_cast<double>(count_))
                : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace quatd::fusion
