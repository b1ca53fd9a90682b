// SPDX-License-Identifier: MIT
// The orientation filter: exact gyro strapdown integration, corrected toward gravity from an
// accelerometer low-passed in an almost-inertial frame, toward magnetic north by rotations
// about the vertical only, with gyro-bias estimation at rest and during motion.
// Params (what the user sets) / Coefficients (derived from Params and the sample period) /
// State (a plain value that can be saved, restored, compared).
#pragma once

#include <cstdint>
#include <optional>

#include "quatd/fusion/imu_sample.hpp"
#include "quatd/fusion/low_pass.hpp"
#include "quatd/fusion/mag_calibrator.hpp"
#include "quatd/fusion/mag_reference.hpp"
#include "quatd/fusion/quaternion.hpp"
#include "quatd/fusion/rest_detector.hpp"
#include "quatd/fusion/speed_aiding.hpp"
#include "quatd/fusion/uncertainty.hpp"

namespace quatd::fusion {

/// What the user tunes. Defaults are the single parameter set used for every benchmark trial
/// (docs/accuracy.md); times in seconds, so behaviour does not depend on the sample rate.
struct Params {
  /// Tilt-correction time constant: of the second-order low-pass applied to the accelerometer
  /// in the almost-inertial frame (linear accelerations average out there), s. Default 2.5.
  double tau_acc_s = 2.5;
  /// Heading-correction time constant (magnetometer), s. Default 9.
  double tau_mag_s = 9.0;
  /// Use magnetometer samples when they come (9D); false gives 6D with a free heading.
  bool use_mag = true;
  /// A larger gap between samples re-initialises the filter, s. Default 0.5.
  double max_gap_s = 0.5;
  /// Fast-convergence phase after (re)initialisation: tilt follows the running mean of the
  /// accelerometer instead of the low-pass, s. Default 1.
  double init_duration_s = 1.0;

  /// Gravity, the accelerometer norm of a body not accelerating, m/s². Default 9.81.
  double gravity_m_s2 = 9.81;
  /// Adaptive accelerometer gain: the tilt correction of a sample whose norm is off gravity by
  /// this much is halved (weight 1 / (1 + (Δ/this)²)), so a burst of strong acceleration is
  /// not followed until the low-pass has averaged it out, m/s²; 0 disables it. Default 15.
  double accel_weight_scale_m_s2 = 15.0;
  /// Adaptive accelerometer gain, rate-of-change part: a sample this far from the short
  /// low-pass of the rest detector (the accelerometer changing fast) gets half weight, m/s²;
  /// 0 disables it. Default 10.
  double accel_rate_weight_scale_m_s2 = 10.0;

  /// Rest detection: gyro deviation from its low-pass below this, deg/s. Default 2.
  double rest_gyro_deg_s = 2.0;
  /// Rest detection: accelerometer deviation from its low-pass below this, m/s². Default 0.5.
  double rest_accel_m_s2 = 0.5;
  /// Rest detection: both conditions must hold this long, s. Default 1.5.
  double rest_min_s = 1.5;
  /// Rest detection: time constant of the low-passes the deviations are taken from, s.
  /// Default 0.5.
  double rest_filter_tau_s = 0.5;

  /// Gyro bias at rest follows the low-passed gyro with this time constant, s. Default 1.5.
  double tau_bias_rest_s = 1.5;
  /// Gyro bias during motion follows the inclination corrections with this time constant, s;
  /// 0 disables motion bias estimation. Default 100.
  double tau_bias_motion_s = 100.0;
  /// Largest gyro bias the estimator may learn: a bound on the bias vector's norm, and rest
  /// (when the bias follows the gyro) needs the low-passed rate within it, so a steady turn
  /// faster than this is never taken for bias, deg/s. Default 2 (a MEMS gyro after its
  /// factory trim; an untrimmed one may need more). A steady turn slower than this with a
  /// still accelerometer (about the vertical) that lasts rest_min_s looks exactly like bias
  /// and is learned as bias (docs/accuracy.md).
  double bias_max_deg_s = 2.0;

  /// Physical bounds: a sample with a component beyond any of these (or a NaN or an infinity)
  /// cannot come from a working sensor and is rejected whole (Diagnostics::rejected). Each is
  /// above the widest full scale of common MEMS parts, so no real reading is lost: ±32 g
  /// accelerometers (LSM6DSO32), ±4000 deg/s gyros (ISM330DHCX, LSM6DSV), ±4912 µT
  /// magnetometers (AK8963, AK09916). m/s², deg/s, µT. Defaults 400, 5000, 10000.
  double max_accel_m_s2 = 400.0;
  double max_gyro_deg_s = 5000.0;
  double max_mag_uT = 10000.0;

  /// Magnetometer rejection: norm deviation from the reference, fraction. Default 0.05 (a
  /// calibrated magnetometer; an uncalibrated one needs more).
  double mag_norm_tolerance = 0.05;
  /// Magnetometer rejection: dip-angle deviation from the reference, deg. Default 5.
  double mag_dip_tolerance_deg = 5.0;
  /// Time constant with which the reference follows accepted samples, s. Default 60.
  double mag_ref_tau_s = 60.0;
  /// A different but consistent field becomes the new reference after this much motion, s.
  /// Default 20.
  double mag_new_ref_s = 20.0;
  /// Only turning faster than this counts toward mag_new_ref_s, deg/s. Default 20.
  double mag_new_ref_min_gyro_deg_s = 20.0;
  /// Heading time constant right after a disturbance ends, s. Default 4.5.
  double tau_mag_recovery_s = 4.5;
  /// Longest fast-recovery phase (it lasts as long as the disturbance did, up to this), s.
  /// Default 10.
  double mag_recovery_max_s = 10.0;

  /// Online magnetometer calibration (docs/calibration.md, "Online calibration"): learn the
  /// hard iron, the soft iron and the magnetometer's lag behind the gyro from the motion, on
  /// top of any calibration applied before the filter. Default false: over whole BROAD trials
  /// it helps a calibrated sensor as well as an uncalibrated one, but until its estimate has
  /// settled (a minute of turning) a calibrated sensor's heading is worse than without it, and
  /// the heading uncertainty does not yet include the calibration's.
  bool mag_calibration = false;
  /// Online calibration: fit the soft iron too, not only the hard iron. Default true.
  bool mag_calibration_soft_iron = true;
  /// Online calibration: a pair of samples is used once the sensor has turned this much
  /// between them, deg. Default 30.
  double mag_cal_pair_deg = 30.0;
  /// Online calibration: a pair spans at most this long (the gyro's drift over it is an
  /// error of the pair), s. Default 2.
  double mag_cal_pair_max_s = 2.0;
  /// Online calibration: the memory of the estimate, in pairs (each pair is at least
  /// mag_cal_pair_deg of rotation); older pairs fade with weight e^(−age/this). Default 1000.
  double mag_cal_memory_pairs = 1000.0;
  /// Online calibration: a-priori spread of the hard iron the filter may find on top of the
  /// applied calibration, per axis (1σ), µT. Default 50 (a magnetometer on a PCB: tens of µT).
  double mag_cal_hard_iron_prior_uT = 50.0;
  /// Online calibration: a-priori spread of the soft-iron terms (1σ), fraction. Default 0.1.
  double mag_cal_soft_iron_prior = 0.1;
  /// Online calibration: a-priori spread of the magnetometer's lag behind the gyro (1σ), s.
  /// Default 0.05 (a magnetometer's output filter and a slower read cycle: milliseconds to
  /// tens of milliseconds; BROAD's: about 12 ms).
  double mag_cal_lag_prior_s = 0.05;
  /// Online calibration: the estimate is applied once the hard iron is known to within this
  /// (1σ, per axis), µT. Default 1.
  double mag_cal_apply_sd_uT = 1.0;
  /// Online calibration: the estimate is solved for at most this often, s; every pair still
  /// adds its information. Default 0.5 (solving costs about as much as the whole rest of a 9D
  /// update, and a pair forms every few samples when the sensor turns fast, while the estimate
  /// moves over tens of seconds).
  double mag_cal_solve_interval_s = 0.5;

  /// Vehicle mode (docs/vehicle.md): the sensor is fixed to a vehicle whose attitude changes
  /// slowly, so an accelerometer sample whose horizontal part (in the current estimate) is
  /// beyond the vehicle gate is taken for the vehicle's acceleration (turning, braking) and
  /// left out of the tilt estimate. Off by default: a handheld sensor's attitude changes
  /// fast, and its tilt errors must be corrected at once.
  bool vehicle = false;
  /// Vehicle gate: the horizontal specific force a sample may have, as an angle from the
  /// vertical, deg. Default 2.
  double vehicle_gate_deg = 2.0;
  /// Vehicle gate: how fast the gate widens while it holds samples back (the growth of a
  /// gyro-only tilt error, a residual gyro bias of a good MEMS part), deg/s. Default 0.05.
  double vehicle_gate_growth_deg_s = 0.05;
  /// Speed aiding (ImuSample::speed_m_s): time constant of the speed low-pass whose
  /// derivative is the longitudinal acceleration, s. Default 0.2 (smooths a speed held
  /// between 10 Hz odometry updates).
  double speed_tau_s = 0.2;
  /// Speed aiding: a speed beyond this (or not finite) is ignored, m/s. Default 150.
  double max_speed_m_s = 150.0;

  /// Rate of the correction steps, Hz. The accelerometer (and magnetometer) samples are
  /// rotated into the almost-inertial frame and summed every sample; the low-pass, the tilt
  /// and heading corrections and the motion bias update run on the window means at about this
  /// rate (every round(rate / this) samples, at least every sample). Far above the
  /// corrections' bandwidth (τ of seconds), it only saves work. Default 100.
  double correction_rate_hz = 100.0;

  /// Uncertainty of the estimate (Filter::uncertainty(), docs/uncertainty.md). It is computed
  /// beside the estimate and never changes it; false skips it (uncertainty() is then zero).
  bool track_uncertainty = true;
  /// The noise model, in the units `quatctl allan --kalibr` writes (docs/noise.md), so that a
  /// sensor's own Allan figures can be set here. The defaults are a typical consumer MEMS IMU:
  /// gyro and accelerometer noise densities of the ICM-20948 datasheet (0.015 °/s/√Hz,
  /// 230 µg/√Hz); the gyro bias random walk of the EuRoC MAV dataset's ADIS16448 sensor.yaml
  /// (1.94e-5, rounded up).
  /// Gyro white noise (angle random walk), `gyroscope_noise_density`, rad/s/√Hz.
  double gyro_noise_density = 2.6e-4;
  /// Gyro bias random walk (rate random walk), `gyroscope_random_walk`, rad/s²/√Hz.
  double gyro_random_walk = 2e-5;
  /// Accelerometer white noise, `accelerometer_noise_density`, m/s²/√Hz.
  double accel_noise_density = 2.3e-3;
  /// What calibration leaves of the accelerometer's offset, per axis (1σ), m/s²: a constant
  /// error of the measured vertical that no averaging removes, a floor of the tilt variance.
  /// Default 0.04 (about 4 mg: a part calibrated on six faces; an uncalibrated one has up to
  /// ±50 mg of zero-g offset, ICM-20948 datasheet). This, gyro_scale_error and
  /// mag_bias_residual_uT are what the datasheets leave open; their defaults were chosen on
  /// BROAD trials 01–21 (docs/uncertainty.md).
  double accel_bias_residual_m_s2 = 0.04;
  /// Magnetometer noise, per axis per sample (1σ), µT. Default 0.4 (the ICM-20948's AK09916:
  /// 0.15 µT/LSB resolution, a few LSB of noise).
  double mag_noise_uT = 0.4;
  /// What calibration leaves of the magnetometer's hard iron, and of the field's local
  /// distortion, per axis (1σ), µT: a floor of the heading variance. Default 0.2.
  double mag_bias_residual_uT = 0.2;
  /// The gyro's gain and axis (misalignment) error after calibration, per axis (1σ),
  /// fraction: a turn of θ leaves an error of about this times θ. Default 0.015 (1.5 %: the
  /// sensitivity tolerance and cross-axis sensitivity of MEMS gyros such as the ICM-20948 are
  /// ±1.5 % and ±2 % before calibration).
  double gyro_scale_error = 0.015;
  /// How far the magnetometer's sample may lag (or lead) the gyro's (1σ about zero), s: a
  /// magnetometer's own output filter and a slower, unsynchronised read cycle. Turning about
  /// the vertical at ω, the field it shows is then τ ω old in heading, an error the heading
  /// follows (at the heading correction's own pace) rather than averages away. Default 0.01
  /// (a 100 Hz magnetometer read at any phase is up to 10 ms stale; chosen on BROAD 01–21,
  /// docs/uncertainty.md). With the online calibration, once it has applied a lag estimate,
  /// that estimate's own uncertainty replaces this.
  double mag_lag_uncertainty_s = 0.01;
  /// How well a sample's time stamp gives the instant it was measured (1σ), s; negative: that
  /// of a stamp anywhere within the sample period, period / √12. Turning at ω, the orientation
  /// at the stamp is then wrong by about σ ω. Default −1.
  double timestamp_uncertainty_s = -1.0;
  /// A-priori gyro bias, per axis (1σ), before any rest, deg/s. Default 1 (about the
  /// standard deviation of a bias uniform within bias_max_deg_s).
  double gyro_bias_prior_deg_s = 1.0;

  /// The sample period is tracked by a slow average; coefficients are recomputed when it moves
  /// by more than this fraction from the period they were made for. Default 0.1.
  double period_tolerance = 0.1;
};

/// Everything derived from Params and the sample period, computed once, not per sample.
struct Coefficients {
  double period_s = 0.0;             ///< the period these are for, s (0: not known yet)
  unsigned window = 1;               ///< samples per correction step
  ButterworthCoefficients accel_lp;  ///< at the correction-step period window · period_s
  RestCoefficients rest;
  MagCoefficients mag;
  MagCalCoefficients mag_cal;
  double bias_rest_alpha = 0.0;   ///< per-sample gain toward the low-passed gyro at rest
  double bias_motion_gain = 0.0;  ///< bias change per rad of inclination correction, rad/s
  double bias_max_rad_s = 0.0;
  double bias_step_max_rad = 0.0;         ///< largest correction one step may feed the motion bias
  double max_accel = 0.0;                 ///< m/s², per component
  double max_gyro = 0.0;                  ///< rad/s, per component
  double max_mag = 0.0;                   ///< µT, per component
  double accel_weight_inv_sq = 0.0;       ///< 1 / accel_weight_scale², s⁴/m²
  double accel_rate_weight_inv_sq = 0.0;  ///< 1 / accel_rate_weight_scale², s⁴/m²
  double gravity_sq = 0.0;                ///< g², m²/s⁴
  double half_inv_gravity = 0.0;          ///< 1 / 2g, s²/m
  double inv_tau_mag = 0.0;               ///< 1/s
  double inv_tau_mag_recovery = 0.0;      ///< 1/s
  // The uncertainty model's figures (docs/uncertainty.md).
  double gyro_psd = 0.0;             ///< gyro white noise, (rad/s)²/Hz
  double bias_psd = 0.0;             ///< gyro bias walk, (rad/s²)²/Hz
  double tilt_gain = 0.0;            ///< first-order equivalent gain per correction step
  double tilt_noise_var = 0.0;       ///< accelerometer white noise of a window mean, rad²
  double tilt_floor_var = 0.0;       ///< accelerometer offset residual, rad²
  double inv_gravity_sq_half = 0.0;  ///< 1 / 2g², s⁴/m²
  double bias_rest_noise_var = 0.0;  ///< error of what the rest estimator follows, (rad/s)²
  double mag_noise_var = 0.0;        ///< µT²
  double mag_floor_var = 0.0;        ///< µT²
  double timestamp_var = 0.0;        ///< s²
  double mag_lag_var = 0.0;          ///< Params::mag_lag_uncertainty_s², s²
  double gyro_scale_var = 0.0;       ///< (gain and axis error)², dimensionless
  double speed_alpha = 1.0;          ///< per-sample gain of the speed low-pass
  double vehicle_tan_gate = 0.0;     ///< tan of the vehicle gate's angle
  double vehicle_gate_growth = 0.0;  ///< rad/s
  double vehicle_gate_relax = 0.0;   ///< per-sample narrowing of a widened gate
};

/// Coefficients for `params` at sample period `period_s` (s).
Coefficients make_coefficients(const Params& params, double period_s) noexcept;

/// What update() decided; flags a controller checks before trusting the output. The accel and
/// mag flags are the verdicts of the latest correction step (one per ~10 ms window of samples).
struct Diagnostics {
  Vec3 gyro_bias;               ///< current estimate, rad/s, sensor frame
  bool initialising = true;     ///< no tilt yet, or still in the fast-convergence phase
  bool rest = false;            ///< the sensor is judged still
  bool rejected = false;        ///< the latest sample was rejected (rejected_samples)
  bool saturated = false;       ///< the latest sample had a saturated channel (saturated_samples)
  bool accel_rejected = false;  ///< the latest window got less than half weight
  double accel_weight = 0.0;    ///< adaptive accelerometer weight of the latest window, [0, 1]
  bool mag_rejected = false;    ///< the latest mag sample was judged disturbed, not used
  bool mag_used = false;        ///< heading is currently tied to magnetic north
  bool mag_recovering = false;  ///< fast heading gain after a disturbance
  bool speed_aided = false;     ///< the latest sample's speed was used (speed aiding)
  bool vehicle_held = false;    ///< the vehicle gate held the latest accelerometer sample back
  double period_s = 0.0;        ///< tracked sample period, s
  std::uint64_t samples = 0;    ///< accepted samples
  /// NaN/inf, a value beyond the physical bounds (Params::max_*), or time not increasing.
  std::uint64_t rejected_samples = 0;
  std::uint64_t saturated_samples = 0;  ///< accepted samples flagged ImuSample::saturated
  std::uint64_t reinitialisations = 0;  ///< gaps longer than max_gap_s, or reset()
};

/// The filter's whole dynamic state; a State copied out and restored gives bit-identical output.
struct State {
  Quaternion q;           ///< output, sensor → earth (ENU), = q_corr ⊗ q_gyro
  Quaternion q_gyro;      ///< gyro-only strapdown orientation, sensor → almost-inertial frame
  Quaternion q_corr;      ///< accumulated corrections, almost-inertial frame → earth
  Vec3 gyro_bias;         ///< rad/s, sensor frame
  Butterworth3 accel_lp;  ///< accelerometer low-pass in the almost-inertial frame, m/s²
  Vec3 accel_mean;        ///< running mean during the fast-convergence phase, m/s²
  std::uint64_t accel_mean_n = 0;
  unsigned window_n = 0;       ///< samples in the current correction window
  Vec3 accel_sum;              ///< Σ accelerometer in the almost-inertial frame, m/s²
  double accel_dev_sum = 0.0;  ///< Σ of the adaptive-gain deviation terms, dimensionless
  // The window's latest magnetometer sample, raw, with the gyro orientation it came with: one
  // sample per correction step is plenty for a heading time constant of seconds, and rotating
  // it only when it is used keeps the per-sample cost of 9D near that of 6D.
  Vec3 mag_latest;       ///< µT, sensor frame
  Vec3 mag_latest_rate;  ///< the bias-corrected gyro with it, rad/s
  Quaternion mag_latest_q_gyro;
  bool mag_pending = false;  ///< a magnetometer sample came in the current window
  RestDetector rest;
  MagReference mag_ref;
  MagCalibrator mag_cal;  ///< online magnetometer calibration, applied to every mag sample
  std::optional<std::int64_t> last_t_ns;
  std::optional<std::int64_t> last_mag_t_ns;  ///< time of the last heading step with mag
  double period_s = 0.0;                      ///< tracked sample period, s (0: not known yet)
  double coefficients_period_s = 0.0;         ///< the period the coefficients were made for, s
  bool tilt_initialised = false;
  bool heading_initialised = false;
  double time_since_init_s = 0.0;
  double time_since_heading_init_s = 0.0;
  std::uint64_t heading_samples = 0;  ///< mag samples used since the heading was initialised
  /// A new segment's heading to take when the tilt is found again without a magnetometer
  /// sample (restart_segment()); none after reset().
  std::optional<double> carried_yaw_rad;
  // The uncertainty (docs/uncertainty.md), propagated to the latest correction step.
  ErrorChannel tilt_error;     ///< per horizontal axis
  ErrorChannel heading_error;  ///< about the vertical; in 6D, the drift since initialisation
  double uncertainty_pending_s = 0.0;  ///< s since the channels were last propagated
  Vec3 last_rate;                      ///< the latest bias-corrected gyro, rad/s, sensor frame
  Vec3 window_rotation;                ///< Σ rate · dt since the last propagation, rad
  Butterworth3 leak_lp;   ///< the tilt low-pass applied to the accelerometer's deviation, m/s²
  double leak_var = 0.0;  ///< what of the linear acceleration leaks into the tilt, rad²
  /// The vertical rate low-passed as the heading correction low-passes the magnetometer, rad/s:
  /// the heading error a magnetometer lag τ leaves is τ times this.
  double heading_lag_rate = 0.0;
  SpeedAiding speed;         ///< speed aiding (ImuSample::speed_m_s)
  VehicleGate vehicle_gate;  ///< Params::vehicle
  friend bool operator==(const State&, const State&) = default;
};

class Filter {
 public:
  explicit Filter(const Params& params = {});

  /// Feeds one sample. Never throws, never allocates, never does I/O. Samples with non-finite
  /// or physically impossible values (Params::max_*) or a time not after the previous one are
  /// rejected (counted, flagged) and change nothing, except a time earlier by more than
  /// max_gap_s: the source's clock jumped, and a new segment starts (restart_segment()). A
  /// saturated sample's accelerometer is left out of the tilt estimate.
  void update(const ImuSample& sample) noexcept;

  /// Sensor → earth (ENU; z up). In 6D (no magnetometer) heading starts near 0 and drifts.
  [[nodiscard]] Quaternion orientation() const noexcept { return state_.q; }
  [[nodiscard]] const Diagnostics& diagnostics() const noexcept { return diag_; }
  /// How wrong orientation() may be (docs/uncertainty.md); zero when
  /// Params::track_uncertainty is off. Never allocates, never throws, always finite.
  [[nodiscard]] Uncertainty uncertainty() const noexcept;
  [[nodiscard]] const State& state() const noexcept { return state_; }
  [[nodiscard]] const Params& params() const noexcept { return params_; }
  [[nodiscard]] const Coefficients& coefficients() const noexcept { return coeffs_; }

  /// Continue from a saved State (coefficients are re-derived from its period).
  void restore(const State& state) noexcept;
  /// Forget the orientation (not the gyro bias, not the magnetic reference) and initialise
  /// again from the next samples.
  void reset() noexcept;
  /// A new segment of the same stream: a gap longer than max_gap_s, time jumping back by more
  /// than that, a replay's next pass (drivers::kSampleNewSegment). Like reset(), the tilt is
  /// found again from gravity, but the heading is not thrown away: with a magnetometer sample
  /// it is found again from the field, without one the previous heading is carried over (in 6D
  /// it would otherwise restart at 0).
  void restart_segment() noexcept;
  /// The body frame of the samples turns by r (a body vector's old coordinates are r ⊗ new ⊗
  /// r*), e.g. a new mounting rotation on reload: the orientation, the bias and the body-frame
  /// state follow at once, so the output does not go through a transient.
  void rotate_body(const Quaternion& r) noexcept;
  /// Rotate about the vertical so that the current heading becomes `yaw_rad` (ENU, from east).
  void set_heading(double yaw_rad) noexcept;
  /// Set the gyro bias estimate, rad/s (e.g. one persisted from an earlier run).
  void set_gyro_bias(const Vec3& bias_rad_s) noexcept;
  /// The online magnetometer calibration as applied, to persist it; none while it has not
  /// applied an estimate (or is off).
  [[nodiscard]] std::optional<MagCalSnapshot> mag_calibration() const noexcept;
  /// Start the online calibration from one persisted from an earlier run (before the first
  /// sample): it is applied at once and is the prior of what is learned next.
  void set_mag_calibration(const MagCalSnapshot& s) noexcept;
  /// Change the parameters without losing the state (SIGHUP reload).
  void set_params(const Params& params) noexcept;

 private:
  void initialise(const ImuSample& s) noexcept;
  void track_period(double dt_s) noexcept;
  void correct(std::int64_t t_ns, const Vec3& gyro) noexcept;
  void correct_tilt() noexcept;
  void correct_heading(std::int64_t t_ns, const Vec3& gyro) noexcept;
  void initialise_heading(const Vec3& mag_earth) noexcept;
  void forget_stale_reference(const FieldShape& was, const FieldShape& is) noexcept;
  void propagate_uncertainty() noexcept;
  [[nodiscard]] double leak_var() const noexcept;
  [[nodiscard]] double heading_measurement_var(const FieldShape& f) const noexcept;
  void correct_tilt_uncertainty(double k, const Vec3& accel_i, const Vec3& gravity_i) noexcept;
  void correct_heading_uncertainty(double k, const FieldShape& f, double vertical_rate) noexcept;
  [[nodiscard]] Vec3 aided_accel(const ImuSample& s, double dt_s) noexcept;
  [[nodiscard]] Vec3 gravity_in_inertial() const noexcept;

  Params params_;
  Coefficients coeffs_;
  State state_;
  Diagnostics diag_;
};

}  // namespace quatd::fusion
