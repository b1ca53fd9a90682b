// SPDX-License-Identifier: MIT
// Magnetic disturbance rejection after Laidig & Seel 2023: a sample is used only when its norm
// and dip angle agree with a learned reference; a different field is adopted as the new
// reference only after it has stayed consistent for a while *during motion* (a magnet fixed to
// the sensor changes the earth-frame dip as the sensor turns, so it never qualifies). After a
// disturbance the heading has drifted on the gyro alone, hence a short faster-gain phase.
#include "quatd/fusion/mag_reference.hpp"

#include <algorithm>
#include <cmath>

namespace quatd::fusion {
namespace {

// cos(dip − ref) = cos dip cos ref + sin dip sin ref: an exact angle test without asin.
bool close_to(const MagCoefficients& c, const FieldShape& f, double norm, double sin_dip,
              double cos_dip) {
  return std::fabs(f.norm - norm) <= c.norm_tolerance * norm &&
         f.cos_dip * cos_dip + f.sin_dip * sin_dip >= c.cos_dip_tolerance;
}

void blend(double alpha, const FieldShape& f, double& norm, double& sin_dip, double& cos_dip) {
  norm += alpha * (f.norm - norm);
  sin_dip += alpha * (f.sin_dip - sin_dip);
  cos_dip += alpha * (f.cos_dip - cos_dip);
  // A blend of two unit vectors with a small alpha is unit to O(α²): one Newton step for
  // 1/√ restores it without a root or a division.
  const double s = 1.5 - 0.5 * (sin_dip * sin_dip + cos_dip * cos_dip);
  sin_dip *= s;
  cos_dip *= s;
}

}  // namespace

MagVerdict MagReference::update(const MagCoefficients& c, const FieldShape& f, double dt_s,
                                bool moving) noexcept {
  if (!known) {
    known = true;
    norm = f.norm;
    sin_dip = f.sin_dip;
    cos_dip = f.cos_dip;
    return {true, false, false};
  }
  const double alpha = std::min(1.0, dt_s / c.ref_tau_s);
  if (close_to(c, f, norm, sin_dip, cos_dip)) {
    if (disturbed_for_s > 0.0) {
      recovery_left_s = std::min(disturbed_for_s, c.recovery_max_s);
      disturbed_for_s = 0.0;
    }
    candidate_known = false;
    blend(alpha, f, norm, sin_dip, cos_dip);
    const bool recovering = recovery_left_s > 0.0;
    recovery_left_s = std::max(0.0, recovery_left_s - dt_s);
    return {true, false, recovering};
  }

  disturbed_for_s += dt_s;
  recovery_left_s = 0.0;
  if (candidate_known && close_to(c, f, candidate_norm, candidate_sin_dip, candidate_cos_dip)) {
    if (moving) candidate_for_s += dt_s;
    blend(alpha, f, candidate_norm, candidate_sin_dip, candidate_cos_dip);
  } else {
    candidate_known = true;
    candidate_norm = f.norm;
    candidate_sin_dip = f.sin_dip;
    candidate_cos_dip = f.cos_dip;
    candidate_for_s = 0.0;
  }
  if (candidate_for_s >= c.new_ref_s) {
    norm = candidate_norm;
    sin_dip = candidate_sin_dip;
    cos_dip = candidate_cos_dip;
    candidate_known = false;
    recovery_left_s = std::min(disturbed_for_s, c.recovery_max_s);
    disturbed_for_s = 0.0;
    return {true, false, true};
  }
  return {false, true, false};
}

}  // namespace quatd::fusion
