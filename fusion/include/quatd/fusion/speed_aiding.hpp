// SPDX-License-Identifier: MIT
// Speed aiding and vehicle gating of the tilt correction (docs/vehicle.md). A sensor fixed to
// a vehicle that moves along its own x axis at speed v has, in sensor axes, the acceleration
// a = (dv/dt) x̂ + ω × (v x̂) = (dv/dt, v ω_z, −v ω_y); the accelerometer measures f = a − g,
// so f − a is the reaction to gravity alone, which is what the tilt correction wants.
#pragma once

#include "quatd/fusion/vec3.hpp"

namespace quatd::fusion {

/// The acceleration in sensor axes of a body moving along its x axis at `speed_m_s` with
/// `dspeed_m_s2` = dv/dt while it turns at `omega_rad_s` (sensor frame): dv/dt x̂ + ω × v x̂.
constexpr Vec3 body_x_motion_acceleration(double speed_m_s, double dspeed_m_s2,
                                          const Vec3& omega_rad_s) noexcept {
  return {dspeed_m_s2, speed_m_s * omega_rad_s.z, -speed_m_s * omega_rad_s.y};
}

/// The speed input's state: a first-order low-pass of the speed whose derivative is the
/// dv/dt estimate. A derivative of the raw input would be a spike at every step of a speed
/// that arrives slower than the IMU (held between updates), and the tilt low-pass would hold
/// each spike for seconds.
struct SpeedAiding {
  double speed_lp = 0.0;  ///< m/s
  double dspeed = 0.0;    ///< the derivative of speed_lp, m/s²
  bool known = false;     ///< speed_lp follows a speed input (false: start afresh)

  /// Takes one speed sample `v` (m/s) `dt_s` after the previous sample; `alpha` is the
  /// low-pass gain for dt_s. Returns dv/dt (0 for the first sample after a pause).
  constexpr double derivative(double v, double dt_s, double alpha) noexcept {
    if (!known || !(dt_s > 0.0)) {
      speed_lp = v;
      dspeed = 0.0;
      known = true;
      return dspeed;
    }
    const double step = alpha * (v - speed_lp);
    speed_lp += step;
    dspeed = step / dt_s;
    return dspeed;
  }
  constexpr void forget() noexcept { known = false; }
  friend constexpr bool operator==(const SpeedAiding&, const SpeedAiding&) = default;
};

/// The vehicle gate: an innovation test on the accelerometer. A vehicle's attitude changes
/// slowly and the gyro carries it through a manoeuvre, so a horizontal specific force (in the
/// current earth estimate) beyond what the attitude error can be is an acceleration of the
/// vehicle (a turn, braking), and that sample says nothing about tilt. The gate is the bound
/// on the attitude error, as an angle: `tan_gate0` when the tilt is being corrected, widened
/// by `growth_rad_s` per second while samples are held back (the error of a gyro-only
/// attitude grows), narrowed again with the tilt correction's own rate `relax` (per-sample
/// gain) while samples pass. A real tilt error beyond the gate is still corrected, later.
struct VehicleGate {
  double widen_rad = 0.0;  ///< how much the gate has widened, rad

  /// Whether the sample with specific force `f_earth` (current earth estimate, m/s²) is
  /// held back; `dt_s` is the time since the previous sample.
  constexpr bool hold(const Vec3& f_earth, double tan_gate0, double growth_rad_s, double relax,
                      double dt_s) noexcept {
    const double t = tan_gate0 + widen_rad;
    const bool held = f_earth.x * f_earth.x + f_earth.y * f_earth.y > t * t * f_earth.z * f_earth.z;
    if (held) {
      widen_rad += growth_rad_s * dt_s;
    } else {
      widen_rad -= relax * widen_rad;
    }
    return held;
  }
  friend constexpr bool operator==(const VehicleGate&, const VehicleGate&) = default;
};

}  // namespace quatd::fusion
