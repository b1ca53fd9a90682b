// SPDX-License-Identifier: MIT
// Motion profiles: body rate, linear acceleration and position as functions of time, from
// which the generator integrates the truth orientation.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "quatd/fusion/quaternion.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::sim {

enum class Motion {
  kStatic,    ///< at rest at the initial orientation
  kRotation,  ///< constant rate about a fixed body axis
  kSine,      ///< a sinusoidal body rate on each axis
  kConing,    ///< the sensor z axis circles on a cone about the vertical
  kRandom,    ///< smooth band-limited random rotation (sums of sinusoids, seeded)
  kVehicle,   ///< a car on a figure-eight: speeding up, braking, turning, with vibration
};
std::string_view to_string(Motion m) noexcept;
/// "static", "rotation", "sine", "coning", "random", "vehicle"; nullopt for anything else.
std::optional<Motion> parse_motion(std::string_view name) noexcept;

/// The parameters of every profile (each profile reads its own). Angles in degrees, rates in
/// degrees per second, at the boundary as users write them.
struct MotionParams {
  /// Initial orientation of static, rotation, sine and random (intrinsic Z-Y-X, ENU yaw from
  /// east). coning starts at Rx(cone_deg), vehicle level and along its path.
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;

  /// rotation: rate about `axis` (sensor frame, need not be unit), °/s.
  double rate_dps = 30.0;
  fusion::Vec3 axis{0.0, 0.0, 1.0};

  /// sine: body rate ω_i(t) = 2π f_i A_i cos(2π f_i t), i.e. per-axis swings of about ±A_i
  /// (degrees) at f_i (Hz).
  fusion::Vec3 amplitude_deg{30.0, 20.0, 45.0};
  fusion::Vec3 frequency_hz{0.2, 0.3, 0.1};

  /// coning: q(t) = Rz(Ωt) Rx(cone_deg) Rz(−Ωt), Ω = 2π cone_hz: the z axis keeps a tilt of
  /// cone_deg while its direction circles the vertical, with no net yaw.
  double cone_deg = 20.0;
  double cone_hz = 0.5;

  /// random: on each axis a sum of 8 sinusoids with frequencies uniform in (0, bandwidth_hz]
  /// and random phases, scaled to an RMS rate of rms_dps.
  double rms_dps = 40.0;
  double bandwidth_hz = 1.0;

  /// vehicle: the path is P(φ) = (size_x sin φ, size_y sin 2φ) m (a figure-eight), with
  /// φ(t) = 2π t / lap_s + speed_mod sin(2π t / speed_mod_period_s) so that the car speeds up
  /// and brakes; body x points along the velocity. speed_mod must keep φ increasing
  /// (speed_mod · lap_s / speed_mod_period_s < 1). Vibration: a vertical acceleration of
  /// vibration_mps2 at vibration_hz, and roll/pitch rates of vibration_dps at 0.7 and
  /// 0.9 × vibration_hz.
  fusion::Vec3 size_m{50.0, 25.0, 0.0};  ///< z unused
  double lap_s = 60.0;
  double speed_mod = 0.2;
  double speed_mod_period_s = 20.0;
  double vibration_mps2 = 0.3;
  double vibration_hz = 12.0;
  double vibration_dps = 1.0;
  /// vehicle: parked (engine running: the vibration goes on) for stand_s, then pulling away:
  /// the speed rises from 0 toward that of the path with time constant pull_away_s. 0 and 0
  /// give a flying start at full speed. Defaults 10 and 6.
  double stand_s = 10.0;
  double pull_away_s = 6.0;
};

/// What a profile says at one instant.
struct Kinematics {
  fusion::Vec3 omega_body;      ///< body rate, sensor frame, rad/s
  fusion::Vec3 accel_earth;     ///< linear acceleration (without gravity), earth frame, m/s²
  fusion::Vec3 position_earth;  ///< m (zero for the rotation-only profiles)
  /// vehicle: the speed along body x, m/s (the body's velocity is speed · body x).
  std::optional<double> speed_m_s{};
};

class MotionProfile {
 public:
  virtual ~MotionProfile() = default;
  /// The orientation at t = 0, sensor → earth.
  [[nodiscard]] virtual fusion::Quaternion initial() const noexcept = 0;
  [[nodiscard]] virtual Kinematics at(double t_s) const noexcept = 0;
};

/// Throws std::invalid_argument naming the parameter for values a profile cannot run with.
/// `seed` feeds the random profile only.
std::unique_ptr<MotionProfile> make_motion(Motion motion, const MotionParams& params,
                                           std::uint64_t seed);

}  // namespace quatd::sim
