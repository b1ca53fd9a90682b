// SPDX-License-Identifier: MIT
// MagReference: the learned undisturbed magnetic field (norm and dip angle) that each
// magnetometer sample is checked against before it may correct the heading.
#pragma once

#include "quatd/fusion/vec3.hpp"

namespace quatd::fusion {

/// Tolerances and times in SI units, derived once from Params.
struct MagCoefficients {
  double norm_tolerance = 0.1;     ///< fraction of the reference norm
  double cos_dip_tolerance = 1.0;  ///< cos of the largest accepted dip-angle deviation
  double ref_tau_s = 20.0;         ///< s, how fast the reference follows accepted samples
  double new_ref_s = 20.0;         ///< s of consistent motion before a new field is accepted
  double new_ref_min_gyro_sq = 0;  ///< (rad/s)², only motion faster than this counts for that
  double recovery_max_s = 10.0;    ///< s, longest fast-recovery phase after a disturbance
};

/// A field sample reduced to what the reference compares: norm and dip angle (as sin, cos).
struct FieldShape {
  double norm = 0.0;     ///< |field|, > 0
  double sin_dip = 0.0;  ///< vertical component / norm (ENU: negative dip points down)
  double cos_dip = 1.0;  ///< horizontal component / norm, > 0
};

/// What one magnetometer sample may do.
struct MagVerdict {
  bool use = false;         ///< correct the heading with it
  bool rejected = false;    ///< judged disturbed (norm or dip off the reference)
  bool recovering = false;  ///< a disturbance just ended: use the faster recovery gain
};

/// The reference and the disturbance bookkeeping; a plain comparable struct.
struct MagReference {
  bool known = false;
  double norm = 0.0;     ///< µT (or whatever unit the samples use)
  double sin_dip = 0.0;  ///< dip angle as sin/cos, so no trig is needed per sample
  double cos_dip = 1.0;
  bool candidate_known = false;  ///< a field seen during a disturbance, maybe the new normal
  double candidate_norm = 0.0;
  double candidate_sin_dip = 0.0;
  double candidate_cos_dip = 1.0;
  double candidate_for_s = 0.0;
  double disturbed_for_s = 0.0;  ///< s since the current disturbance began
  double recovery_left_s = 0.0;  ///< s of fast recovery still to go

  /// Judges one sample, seen in the earth frame, `dt_s` after the previous magnetometer
  /// sample; `moving` says whether the body turns fast enough for the candidate test (a field
  /// that stays consistent while the sensor turns is fixed to the earth).
  MagVerdict update(const MagCoefficients& c, const FieldShape& f, double dt_s,
                    bool moving) noexcept;
  friend constexpr bool operator==(const MagReference&, const MagReference&) = default;
};

}  // namespace quatd::fusion
