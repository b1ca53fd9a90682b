// SPDX-License-Identifier: MIT
// The orientation filter, in the structure of Laidig & Seel 2023 (VQF): the gyro alone is
// strapdown-integrated into q_gyro (sensor → an almost-inertial frame I); every accelerometer
// sample is rotated into I and low-passed there, where gravity is constant and linear
// accelerations average out; q_corr (I → earth) is then the rotation that puts the low-passed
// vector on the vertical, and the heading correction is a rotation of q_corr about the
// vertical only. Output q = q_corr ⊗ q_gyro.
//
// Per-sample cost is kept near that of the bare gyro step: each sample only rotates its
// accelerometer reading into frame I and adds it to a window sum (and keeps its magnetometer
// reading); the low-pass and the corrections run once per window at ~100 Hz, far above their
// bandwidth.
// The corrections are first-order quaternions (they are tiny, and what they leave undone the
// next step sees), renormalised by a Newton step; no trig outside the gyro step in the steady
// state; coefficients are computed only when the sample period changes.
#include "quatd/fusion/filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace quatd::fusion {
namespace {

// Norm and dip of an earth-frame field (ENU: z up); zero norm when it has no horizontal part.
FieldShape field_shape(const Vec3& m) noexcept {
  const double h = std::sqrt(m.x * m.x + m.y * m.y);
  const double n = std::sqrt(h * h + m.z * m.z);
  if (!(h > 0.0)) return {0.0, 0.0, 1.0};
  return {n, m.z / n, h / n};
}

constexpr Vec3 kUp{0.0, 0.0, 1.0};
constexpr double kDeg = std::numbers::pi / 180.0;
// Weight of the period tracker: ~100 samples, so one odd Δt barely moves it.
constexpr double kPeriodAlpha = 0.01;

// Written so that NaN fails too: every comparison with NaN is false.
bool within(const Vec3& v, double m) {
  return std::fabs(v.x) <= m && std::fabs(v.y) <= m && std::fabs(v.z) <= m;
}

// Finite and physically possible; what fails cannot come from a working sensor, and one such
// value would otherwise dominate the low-passes (or overflow their squared norms) for minutes.
bool sample_plausible(const ImuSample& s, const Coefficients& c) {
  return within(s.gyro, c.max_gyro) && within(s.accel, c.max_accel) &&
         (!s.mag || within(*s.mag, c.max_mag));
}

// The tilt variance of a first sample whose period (hence noise) is not known yet: (5.7°)², what a
// sample that may be moving says of the vertical; the fast-convergence phase averages it away.
constexpr double kUnknownTiltVar = 0.01;

// Above this tilt (tan² of ~5.7°) the tilt correction takes the exact path.
constexpr double kFirstOrderTiltSq = 0.01;

// One Newton step toward |q| = 1, q · (3 − |q|²)/2, for a q already within ~1e-6 of unit
// (products of first-order corrections); a full normalisation otherwise. No root, no division
// in the usual case.
Quaternion renormalized(const Quaternion& q) {
  const double n2 = squared_norm(q);
  if (std::fabs(n2 - 1.0) < 1e-6) return q * (1.5 - 0.5 * n2);
  return normalized(q);
}

// The uncertainty model's coefficients (docs/uncertainty.md).
void set_uncertainty_coefficients(const Params& p, Coefficients& c) {
  c.gyro_psd = p.gyro_noise_density * p.gyro_noise_density;
  c.bias_psd = p.gyro_random_walk * p.gyro_random_walk;
  const double step_s = c.period_s * c.window;
  // The second-order Butterworth of the tilt (f_c = √2 / 2πτ) has a noise-equivalent bandwidth
  // of 1.1107 f_c = 1/4τ, that of a first-order low-pass of time constant τ, and the same lag
  // behind a ramp (τ): to white noise and to a drift it is the first-order update of gain T/τ.
  c.tilt_gain = p.tau_acc_s > 0.0 ? std::min(step_s / p.tau_acc_s, 1.0) : 1.0;
  const double g_sq = p.gravity_m_s2 * p.gravity_m_s2;
  c.inv_gravity_sq_half = g_sq > 0.0 ? 0.5 / g_sq : 0.0;
  // A window mean of white noise of density N has variance N²/T; the angle is that over g².
  c.tilt_noise_var = g_sq > 0.0 && step_s > 0.0
                         ? p.accel_noise_density * p.accel_noise_density / (step_s * g_sq)
                         : 0.0;
  c.tilt_floor_var =
      g_sq > 0.0 ? p.accel_bias_residual_m_s2 * p.accel_bias_residual_m_s2 / g_sq : 0.0;
  // At rest the bias follows the gyro through two exponential low-passes in series (τ_rest
  // filter, then τ_bias_rest): white noise of density N leaves N² / 2(τ₁ + τ₂) there. The
  // per-sample update b⁺ = (1−α) b + α m settles at α r / (2 − α), so r is chosen to match.
  const double tau_sum = p.rest_filter_tau_s + p.tau_bias_rest_s;
  const double a = c.bias_rest_alpha;
  c.bias_rest_noise_var =
      a > 0.0 && tau_sum > 0.0 ? c.gyro_psd * (2.0 - a) / (2.0 * a * tau_sum) : 0.0;
  c.mag_noise_var = p.mag_noise_uT * p.mag_noise_uT;
  c.mag_floor_var = p.mag_bias_residual_uT * p.mag_bias_residual_uT;
  // A sample stamped anywhere within its period (uniformly) has σ_t = period / √12.
  const double st =
      p.timestamp_uncertainty_s >= 0.0 ? p.timestamp_uncertainty_s : c.period_s / std::sqrt(12.0);
  c.timestamp_var = st * st;
  c.mag_lag_var = p.mag_lag_uncertainty_s * p.mag_lag_uncertainty_s;
  c.gyro_scale_var = p.gyro_scale_error * p.gyro_scale_error;
}

}  // namespace

Coefficients make_coefficients(const Params& p, double period_s) noexcept {
  Coefficients c;
  c.period_s = period_s;
  const double rate_ratio =
      p.correction_rate_hz > 0.0 && period_s > 0.0 ? 1.0 / (period_s * p.correction_rate_hz) : 1.0;
  c.window = static_cast<unsigned>(std::clamp(std::lround(rate_ratio), 1L, 1000L));
  c.accel_lp = butterworth_coefficients(p.tau_acc_s, period_s * c.window);
  c.rest.alpha = exponential_gain(p.rest_filter_tau_s, period_s);
  c.rest.gyro_dev_sq = std::pow(p.rest_gyro_deg_s * kDeg, 2);
  c.rest.accel_dev_sq = p.rest_accel_m_s2 * p.rest_accel_m_s2;
  // |bias| ≤ √3 · per-component bound, plus the allowed deviation.
  // Rest means the sensor is not turning: a low-passed rate beyond the largest bias we may
  // learn is a turn, however steady (the deviation test alone takes a constant rate for rest).
  c.rest.gyro_lp_max_sq = std::pow(p.bias_max_deg_s * kDeg, 2);
  c.rest.min_duration_s = p.rest_min_s;
  c.mag.norm_tolerance = p.mag_norm_tolerance;
  c.mag.cos_dip_tolerance = std::cos(p.mag_dip_tolerance_deg * kDeg);
  c.mag.ref_tau_s = p.mag_ref_tau_s;
  c.mag.new_ref_s = p.mag_new_ref_s;
  c.mag.new_ref_min_gyro_sq = std::pow(p.mag_new_ref_min_gyro_deg_s * kDeg, 2);
  c.mag.recovery_max_s = p.mag_recovery_max_s;
  c.mag_cal.enabled = p.mag_calibration && p.use_mag;
  c.mag_cal.soft_iron = p.mag_calibration_soft_iron;
  c.mag_cal.sin_sq_half_min = std::pow(std::sin(0.5 * p.mag_cal_pair_deg * kDeg), 2);
  c.mag_cal.pair_max_s = p.mag_cal_pair_max_s;
  c.mag_cal.forget = p.mag_cal_memory_pairs > 0.0 ? std::exp(-1.0 / p.mag_cal_memory_pairs) : 1.0;
  // A pair's residual: the noise of two samples.
  c.mag_cal.inv_residual_var = 1.0 / std::max(2.0 * p.mag_noise_uT * p.mag_noise_uT, 1e-6);
  c.mag_cal.prior_offset_info =
      1.0 / std::max(p.mag_cal_hard_iron_prior_uT * p.mag_cal_hard_iron_prior_uT, 1e-12);
  c.mag_cal.prior_lag_info = 1.0 / std::max(p.mag_cal_lag_prior_s * p.mag_cal_lag_prior_s, 1e-12);
  c.mag_cal.apply_var = p.mag_cal_apply_sd_uT * p.mag_cal_apply_sd_uT;
  c.mag_cal.solve_interval_ns =
      static_cast<std::int64_t>(std::clamp(p.mag_cal_solve_interval_s, 0.0, 3600.0) * 1e9);
  c.mag_cal.prior_soft_info =
      1.0 / std::max(p.mag_cal_soft_iron_prior * p.mag_cal_soft_iron_prior, 1e-12);
  c.bias_rest_alpha = exponential_gain(p.tau_bias_rest_s, period_s);
  c.bias_motion_gain = p.tau_bias_motion_s > 0.0 ? 1.0 / p.tau_bias_motion_s : 0.0;
  c.bias_max_rad_s = p.bias_max_deg_s * kDeg;
  // A bias within the bound tilts the estimate by at most this much per correction step, so a
  // larger correction (start-up, a jolt, a saturated gyro) is not evidence of that size.
  c.bias_step_max_rad = c.bias_max_rad_s * period_s * c.window;
  c.max_accel = p.max_accel_m_s2;
  c.max_gyro = p.max_gyro_deg_s * kDeg;
  c.max_mag = p.max_mag_uT;
  c.gravity_sq = p.gravity_m_s2 * p.gravity_m_s2;
  c.half_inv_gravity = p.gravity_m_s2 > 0.0 ? 0.5 / p.gravity_m_s2 : 0.0;
  c.accel_rate_weight_inv_sq =
      p.accel_rate_weight_scale_m_s2 > 0.0
          ? 1.0 / (p.accel_rate_weight_scale_m_s2 * p.accel_rate_weight_scale_m_s2)
          : 0.0;
  c.accel_weight_inv_sq = p.accel_weight_scale_m_s2 > 0.0
                              ? 1.0 / (p.accel_weight_scale_m_s2 * p.accel_weight_scale_m_s2)
                              : 0.0;
  c.inv_tau_mag = p.tau_mag_s > 0.0 ? 1.0 / p.tau_mag_s : 0.0;
  c.inv_tau_mag_recovery = p.tau_mag_recovery_s > 0.0 ? 1.0 / p.tau_mag_recovery_s : 0.0;
  set_uncertainty_coefficients(p, c);
  c.speed_alpha = exponential_gain(p.speed_tau_s, period_s);
  c.vehicle_tan_gate = std::tan(p.vehicle_gate_deg * kDeg);
  c.vehicle_gate_growth = p.vehicle_gate_growth_deg_s * kDeg;
  c.vehicle_gate_relax = exponential_gain(p.tau_acc_s, period_s);
  return c;
}

Filter::Filter(const Params& params) : params_(params), coeffs_(make_coefficients(params, 0.0)) {
  const double prior = std::pow(params_.gyro_bias_prior_deg_s * kDeg, 2);
  state_.tilt_error.bias_var = prior;
  state_.heading_error.bias_var = prior;
}

Uncertainty Filter::uncertainty() const noexcept {
  if (!params_.track_uncertainty) return {};
  const double t = state_.uncertainty_pending_s;
  const ErrorChannel tilt = state_.tilt_error.propagated(t, coeffs_.gyro_psd, coeffs_.bias_psd);
  const ErrorChannel head = state_.heading_error.propagated(t, coeffs_.gyro_psd, coeffs_.bias_psd);
  // A constant error of the measurement stays in the estimate whatever its latest verdict.
  double heading_floor = 0.0;
  if (state_.heading_initialised && params_.use_mag && state_.mag_ref.known) {
    const double h = state_.mag_ref.norm * state_.mag_ref.cos_dip;
    // Learning the hard iron online, what is applied is known only as well as the estimate
    // and as close as it is to it.
    const double cal_var =
        coeffs_.mag_cal.enabled ? state_.mag_cal.applied_offset_var(coeffs_.mag_cal) : 0.0;
    if (h > 0.0) heading_floor = (coeffs_.mag_floor_var + cal_var) / (h * h);
  }
  // The instant the orientation is for is known only to σ_t: an error of σ_t ω about the
  // rotation axis, split into its horizontal (tilt, per axis) and vertical parts.
  const Vec3 w = rotate(state_.q, state_.last_rate);
  const double st_sq = coeffs_.timestamp_var;
  // Finite whatever came in: NaN (which no comparison passes) and overflow go to the cap.
  const auto finite = [](double v) {
    return v >= 0.0 && v < kHeadingVarianceCap ? v : kHeadingVarianceCap;
  };
  // A magnetometer lag τ is a systematic heading error the correction follows: τ times the
  // vertical rate as the heading correction has low-passed it.
  const double lag_var = state_.mag_cal.applied ? state_.mag_cal.lag_var : coeffs_.mag_lag_var;
  const double lag = lag_var * state_.heading_lag_rate * state_.heading_lag_rate;
  return {finite(tilt.angle_var + leak_var() + coeffs_.tilt_floor_var +
                 0.5 * st_sq * (w.x * w.x + w.y * w.y)),
          finite(head.angle_var + heading_floor + lag + st_sq * w.z * w.z)};
}

double Filter::leak_var() const noexcept {
  // The low-pass passes the accelerometer's white noise too, k/2 of its window variance: the
  // channel counts that already.
  return std::max(0.0, state_.leak_var - 0.5 * coeffs_.tilt_gain * coeffs_.tilt_noise_var);
}

void Filter::propagate_uncertainty() noexcept {
  const double t = state_.uncertainty_pending_s;
  state_.uncertainty_pending_s = 0.0;
  if (!params_.track_uncertainty) return;
  state_.tilt_error = state_.tilt_error.propagated(t, coeffs_.gyro_psd, coeffs_.bias_psd);
  state_.heading_error = state_.heading_error.propagated(t, coeffs_.gyro_psd, coeffs_.bias_psd);
  // The gyro's gain and axis errors turn the step's rotation Δθ into an angle error of
  // σ_s |Δθ| per axis: coherent within the step, taken as independent between steps (the
  // motion changes its axis, and a movement back undoes it).
  const double scale = coeffs_.gyro_scale_var * squared_norm(state_.window_rotation);
  state_.window_rotation = {};
  state_.tilt_error.angle_var += scale;
  state_.heading_error.angle_var =
      std::min(state_.heading_error.angle_var + scale, kHeadingVarianceCap);
}

void Filter::correct_tilt_uncertainty(double k, const Vec3& accel_i,
                                      const Vec3& gravity_i) noexcept {
  if (!params_.track_uncertainty) return;
  // The window's deviation from the gravity estimate (linear acceleration and noise), and the
  // part of a vector across the vertical, half per horizontal axis, as an angle variance.
  const Vec3 d = accel_i - gravity_i;
  const double g_sq = squared_norm(gravity_i);
  const auto across_var = [&](const Vec3& v) {
    const double along = g_sq > 0.0 ? dot(v, gravity_i) * dot(v, gravity_i) / g_sq : 0.0;
    return std::max(0.0, squared_norm(v) - along) * coeffs_.inv_gravity_sq_half;
  };
  double r = coeffs_.tilt_noise_var;
  if (diag_.initialising) {
    // The running mean of the first second treats every window alike: the deviation is the
    // measurement's error.
    r = std::max(r, across_var(d));
    state_.leak_lp = {};
    state_.leak_var = 0.0;
  } else {
    // The low-pass passes the linear acceleration as it passes any input: what of it leaks
    // into the gravity estimate is the same low-pass of the deviation (a fast back-and-forth
    // movement is averaged out, a slow one is not). Its square, averaged over τ_acc, is a
    // variance of the tilt beside the channel's, which then sees white noise only.
    const Vec3 leak = state_.leak_lp.step(coeffs_.accel_lp, d);
    state_.leak_var += coeffs_.tilt_gain * (across_var(leak) - state_.leak_var);
  }
  const bool learns_bias =
      !diag_.initialising && !state_.rest.rest && coeffs_.bias_motion_gain > 0.0;
  state_.tilt_error.correct(k, learns_bias ? k * coeffs_.bias_motion_gain : 0.0, r);
}

double Filter::heading_measurement_var(const FieldShape& f) const noexcept {
  if (!(f.cos_dip > 0.0)) return kHeadingVarianceCap;
  const double tan_dip_sq = f.sin_dip * f.sin_dip / (f.cos_dip * f.cos_dip);
  const double h = f.norm * f.cos_dip;
  // A tilt error about the north axis moves the vertical field into east: heading error
  // tan(dip) · tilt. A disturbance that passed the reference test deflects the horizontal
  // field by about its size relative to the field, over cos(dip).
  double disturbance = 0.0;
  const MagReference& ref = state_.mag_ref;
  if (ref.known && ref.norm > 0.0) {
    const double dn = f.norm / ref.norm - 1.0;
    const double ddip_sq =
        2.0 * std::max(0.0, 1.0 - (f.cos_dip * ref.cos_dip + f.sin_dip * ref.sin_dip));
    // The sample's own noise makes about 2σ²/|m|² of the two deviations: the measurement noise
    // term below already has it.
    disturbance =
        std::max(0.0, (dn * dn + ddip_sq - 2.0 * coeffs_.mag_noise_var / (f.norm * f.norm)) /
                          (f.cos_dip * f.cos_dip));
  }
  return coeffs_.mag_noise_var / (h * h) +
         tan_dip_sq * (state_.tilt_error.angle_var + leak_var() + coeffs_.tilt_floor_var) +
         disturbance;
}

void Filter::correct_heading_uncertainty(double k, const FieldShape& f,
                                         double vertical_rate) noexcept {
  if (!params_.track_uncertainty) return;
  state_.heading_error.correct(k, 0.0, heading_measurement_var(f));
  state_.heading_lag_rate += k * (vertical_rate - state_.heading_lag_rate);
}

void Filter::restore(const State& state) noexcept {
  state_ = state;
  coeffs_ = make_coefficients(params_, state_.coefficients_period_s);
  diag_.gyro_bias = state_.gyro_bias;
}

void Filter::set_params(const Params& params) noexcept {
  params_ = params;
  coeffs_ = make_coefficients(params_, state_.coefficients_period_s);
}

std::optional<MagCalSnapshot> Filter::mag_calibration() const noexcept {
  if (!coeffs_.mag_cal.enabled || !state_.mag_cal.applied) return std::nullopt;
  return state_.mag_cal.snapshot();
}

void Filter::set_mag_calibration(const MagCalSnapshot& s) noexcept {
  state_.mag_cal.restart_from(s, true);
}

void Filter::set_gyro_bias(const Vec3& bias_rad_s) noexcept {
  state_.gyro_bias = bias_rad_s;
  diag_.gyro_bias = bias_rad_s;
}

void Filter::reset() noexcept {
  State fresh;
  fresh.gyro_bias = state_.gyro_bias;
  // The bias (and what is known of it) survives; the angles start again.
  fresh.tilt_error.bias_var = state_.tilt_error.bias_var;
  fresh.heading_error.bias_var = state_.heading_error.bias_var;
  fresh.mag_ref = state_.mag_ref;
  fresh.mag_cal = state_.mag_cal;
  fresh.mag_cal.break_chain();
  fresh.mag_ref.candidate_known = false;
  fresh.mag_ref.disturbed_for_s = 0.0;
  fresh.mag_ref.recovery_left_s = 0.0;
  fresh.period_s = state_.period_s;
  fresh.coefficients_period_s = state_.coefficients_period_s;
  state_ = fresh;
  diag_.initialising = true;
  diag_.mag_used = false;
  ++diag_.reinitialisations;
}

void Filter::restart_segment() noexcept {
  std::optional<double> yaw;
  if (state_.tilt_initialised) yaw = to_euler(state_.q).yaw;
  reset();
  state_.carried_yaw_rad = yaw;
}

void Filter::rotate_body(const Quaternion& r) noexcept {
  const Quaternion r_inv = conjugate(r);
  state_.q_gyro = normalized(state_.q_gyro * r);
  state_.q = state_.q_corr * state_.q_gyro;
  state_.gyro_bias = rotate(r_inv, state_.gyro_bias);
  state_.mag_latest = rotate(r_inv, state_.mag_latest);
  state_.mag_latest_rate = rotate(r_inv, state_.mag_latest_rate);
  state_.mag_latest_q_gyro = normalized(state_.mag_latest_q_gyro * r);
  state_.mag_cal.rotate_body(r);
  // Its low-passes are body-frame vectors; rest has to be seen again in the new frame.
  state_.rest = RestDetector{};
  diag_.gyro_bias = state_.gyro_bias;
}

void Filter::set_heading(double yaw_rad) noexcept {
  const EulerZYX e = to_euler(state_.q);
  state_.q_corr = normalized(from_rotation_vector({0.0, 0.0, yaw_rad - e.yaw}) * state_.q_corr);
  state_.q = state_.q_corr * state_.q_gyro;
}

void Filter::track_period(double dt_s) noexcept {
  if (state_.period_s == 0.0) {
    state_.period_s = dt_s;
  } else {
    state_.period_s += kPeriodAlpha * (dt_s - state_.period_s);
  }
  if (std::fabs(state_.period_s - coeffs_.period_s) > params_.period_tolerance * coeffs_.period_s) {
    coeffs_ = make_coefficients(params_, state_.period_s);
    state_.coefficients_period_s = state_.period_s;
  }
}

void Filter::initialise(const ImuSample& s) noexcept {
  state_.q_gyro = Quaternion::identity();
  state_.q_corr = from_two_vectors(s.accel, kUp);
  state_.q = state_.q_corr;
  state_.accel_mean = s.accel;
  state_.accel_mean_n = 1;
  state_.window_n = 0;
  state_.accel_sum = {};
  state_.accel_dev_sum = 0.0;
  state_.mag_pending = false;
  state_.rest = RestDetector{};
  state_.tilt_initialised = true;
  state_.time_since_init_s = 0.0;
  diag_.initialising = true;
  diag_.accel_weight = 1.0;
  // One sample: the tilt is that sample's, its error the per-sample accelerometer noise (the
  // fast-convergence phase then averages it as a running mean). The heading is defined here
  // (6D: the drift is counted from this instant).
  state_.tilt_error.angle_var = coeffs_.period_s > 0.0
                                    ? coeffs_.tilt_noise_var * static_cast<double>(coeffs_.window)
                                    : kUnknownTiltVar;
  state_.tilt_error.cross = 0.0;
  state_.heading_error.angle_var = 0.0;
  state_.heading_error.cross = 0.0;
  state_.uncertainty_pending_s = 0.0;
}

void Filter::correct_tilt() noexcept {
  const double inv_n = 1.0 / static_cast<double>(state_.window_n);
  const Vec3 accel_i = inv_n * state_.accel_sum;
  const double weight = 1.0 / (1.0 + inv_n * state_.accel_dev_sum);
  diag_.accel_weight = weight;
  diag_.accel_rejected = weight < 0.5;

  Vec3 filtered;
  const bool fast = state_.time_since_init_s < params_.init_duration_s || coeffs_.period_s == 0.0;
  diag_.initialising = fast;
  if (fast) {
    ++state_.accel_mean_n;
    state_.accel_mean +=
        (1.0 / static_cast<double>(state_.accel_mean_n)) * (accel_i - state_.accel_mean);
    filtered = state_.accel_mean;
    state_.accel_lp.settle(coeffs_.accel_lp, state_.accel_mean);
  } else {
    // Every sample goes into the low-pass, accelerating or not: in the almost-inertial frame
    // the integral of a linear acceleration over a movement that ends at rest is zero, and
    // leaving some samples out would break that.
    filtered = state_.accel_lp.step(coeffs_.accel_lp, accel_i);
  }

  const Vec3 a = rotate(state_.q_corr, filtered);
  Quaternion corr{1.0, 0.0, 0.0, 0.0};
  const double h_sq = a.x * a.x + a.y * a.y;
  if (a.z > 0.0 && h_sq < kFirstOrderTiltSq * a.z * a.z) {
    // The usual case, a small remaining tilt: the first-order quaternion of the rotation that
    // takes a to the vertical (axis ∝ a × z). What it leaves undone (a third-order amount) is
    // seen and corrected by the next step.
    const double k = 0.5 / a.z;
    corr = {1.0, a.y * k, -a.x * k, 0.0};
  } else {
    // Exact for any angle: cos(θ/2) = √((1 + u_z)/2), u = a/|a|.
    const double n = std::sqrt(h_sq + a.z * a.z);
    if (!(n > 0.0)) return;
    const double cw2 = 0.5 * (1.0 + a.z / n);
    if (cw2 > 1e-12) {
      const double cw = std::sqrt(cw2);
      const double k = 0.5 / (cw * n);
      corr = {cw, a.y * k, -a.x * k, 0.0};
    } else {
      corr = {0.0, 1.0, 0.0, 0.0};  // upside down: any horizontal half turn
    }
  }

  // The adaptive gain: while the body accelerates, apply only part of the correction. The
  // low-pass above still sees every sample, so what is held back now is applied later.
  corr.x *= weight;
  corr.y *= weight;
  correct_tilt_uncertainty(
      fast ? 1.0 / static_cast<double>(state_.accel_mean_n) : weight * coeffs_.tilt_gain, accel_i,
      filtered);

  if (!fast && !state_.rest.rest && coeffs_.bias_motion_gain > 0.0) {
    // A bias error β makes the corrections average −R β dt (horizontal part); mapped back to
    // the sensor frame (with the latest output) they are −β dt, so the bias moves toward the
    // truth with time constant τ_bias_motion.
    Vec3 c_earth{2.0 * corr.x, 2.0 * corr.y, 0.0};
    const double c_sq = squared_norm(c_earth);
    const double c_max = coeffs_.bias_step_max_rad;
    if (c_sq > c_max * c_max) c_earth = (c_max / std::sqrt(c_sq)) * c_earth;
    state_.gyro_bias -= coeffs_.bias_motion_gain * rotate(conjugate(state_.q), c_earth);
  }
  state_.q_corr = renormalized(corr * state_.q_corr);
}

void Filter::initialise_heading(const Vec3& m) noexcept {
  if (m.x == 0.0 && m.y == 0.0) return;
  if (params_.track_uncertainty) {
    // The heading is that one sample's: its error is the measurement's.
    state_.heading_error.angle_var = heading_measurement_var(field_shape(m));
    state_.heading_error.cross = 0.0;
  }
  state_.q_corr =
      normalized(from_rotation_vector({0.0, 0.0, std::atan2(m.x, m.y)}) * state_.q_corr);
  state_.heading_initialised = true;
  state_.time_since_heading_init_s = 0.0;
  state_.heading_samples = 1;
  diag_.mag_used = true;
  diag_.mag_rejected = false;
}

void Filter::forget_stale_reference(const FieldShape& was, const FieldShape& is) noexcept {
  // A calibration far from the one before (the first estimate of an uncalibrated sensor):
  // what was learned with the old one says nothing, so learn the reference again, and find the
  // heading again as after initialisation. A smaller change is left to the reference, which
  // follows the accepted samples.
  if (std::fabs(is.norm - was.norm) > 0.5 * coeffs_.mag.norm_tolerance * was.norm ||
      is.sin_dip * was.sin_dip + is.cos_dip * was.cos_dip <
          std::cos(0.5 * std::acos(coeffs_.mag.cos_dip_tolerance))) {
    state_.mag_ref = MagReference{};
    state_.time_since_heading_init_s = 0.0;
    state_.heading_samples = 0;
  }
}

void Filter::correct_heading(std::int64_t t_ns, const Vec3& gyro) noexcept {
  const double dt_m =
      state_.last_mag_t_ns
          ? std::min(static_cast<double>(t_ns - *state_.last_mag_t_ns) * 1e-9, params_.max_gap_s)
          : 0.0;
  state_.last_mag_t_ns = t_ns;
  const Quaternion q_mag = state_.q_corr * state_.mag_latest_q_gyro;
  const std::optional<Vec3> before = state_.mag_cal.update(
      coeffs_.mag_cal, state_.mag_latest, state_.mag_latest_rate, state_.mag_latest_q_gyro, t_ns);
  const Vec3 m = rotate(q_mag, state_.mag_cal.apply(state_.mag_latest, state_.mag_latest_rate));
  const FieldShape f = field_shape(m);
  if (before) forget_stale_reference(field_shape(rotate(q_mag, *before)), f);
  if (!(f.norm > 0.0)) {
    diag_.mag_rejected = true;
    return;
  }
  const Vec3 w = gyro - state_.gyro_bias;
  const MagVerdict v = state_.mag_ref.update(coeffs_.mag, f, dt_m,
                                             squared_norm(w) > coeffs_.mag.new_ref_min_gyro_sq);
  diag_.mag_rejected = v.rejected;
  diag_.mag_recovering = v.recovering;
  if (!state_.heading_initialised) {
    initialise_heading(m);
    return;
  }
  diag_.mag_used = v.use;
  if (!v.use) return;
  state_.time_since_heading_init_s += dt_m;
  double k = dt_m * (v.recovering ? coeffs_.inv_tau_mag_recovery : coeffs_.inv_tau_mag);
  double error = 0.0;
  if (state_.time_since_heading_init_s < params_.tau_mag_s) {
    // Fast initial heading: a running mean of the heading error over the first τ_mag; it
    // needs the exact angle.
    ++state_.heading_samples;
    k = std::max(k, 1.0 / static_cast<double>(state_.heading_samples));
    error = std::atan2(m.x, m.y);
  } else {
    // The heading error is the angle of the horizontal field from north (+y, ENU). Its sine
    // x/h has the same sign and the same small-angle value, and the loop only ever applies a
    // small fraction of it, so the sine serves as long as the field points north-ish.
    error = m.y > 0.0 ? m.x / (f.norm * f.cos_dip) : std::atan2(m.x, m.y);
  }
  k = std::min(k, 1.0);
  correct_heading_uncertainty(k, f, rotate(q_mag, w).z);
  const double half = 0.5 * k * error;
  // (1, 0, 0, half) normalised; 1/√(1 + half²) to second order when half is tiny.
  const double half_sq = half * half;
  const double c = half_sq < 1e-6 ? 1.0 - 0.5 * half_sq : 1.0 / std::sqrt(1.0 + half_sq);
  state_.q_corr = Quaternion{c, 0.0, 0.0, half * c} * state_.q_corr;
  diag_.mag_used = true;
}

void Filter::correct(std::int64_t t_ns, const Vec3& gyro) noexcept {
  propagate_uncertainty();
  correct_tilt();
  // A bound on the norm (not per axis), the same bound rest detection uses: a rate the
  // rest detector would call a turn can never be held as bias.
  const double bmax = coeffs_.bias_max_rad_s;
  const double b_sq = squared_norm(state_.gyro_bias);
  if (b_sq > bmax * bmax) state_.gyro_bias = (bmax / std::sqrt(b_sq)) * state_.gyro_bias;
  if (state_.mag_pending) {
    correct_heading(t_ns, gyro);
  } else {
    diag_.mag_rejected = false;
    diag_.mag_recovering = false;
    // No magnetometer for longer than a gap we would integrate through: heading is free.
    if (diag_.mag_used &&
        (!state_.last_mag_t_ns ||
         static_cast<double>(t_ns - *state_.last_mag_t_ns) * 1e-9 > params_.max_gap_s))
      diag_.mag_used = false;
  }
  state_.window_n = 0;
  state_.accel_sum = {};
  state_.accel_dev_sum = 0.0;
  state_.mag_pending = false;
}

Vec3 Filter::gravity_in_inertial() const noexcept {
  return rotate(conjugate(state_.q_corr), Vec3{0.0, 0.0, params_.gravity_m_s2});
}

Vec3 Filter::aided_accel(const ImuSample& s, double dt_s) noexcept {
  diag_.speed_aided = s.speed_m_s && std::fabs(*s.speed_m_s) <= params_.max_speed_m_s;
  if (!diag_.speed_aided) {
    state_.speed.forget();
    return s.accel;
  }
  const double v = *s.speed_m_s;
  const double dv = state_.speed.derivative(v, dt_s, coeffs_.speed_alpha);
  return s.accel - body_x_motion_acceleration(v, dv, s.gyro - state_.gyro_bias);
}

void Filter::update(const ImuSample& s) noexcept {
  const bool not_after = state_.last_t_ns && s.t_ns <= *state_.last_t_ns;
  // A clock that jumps back by more than a gap starts a new segment; rejecting every sample
  // until the time caught up again would leave the output frozen for as long as the jump.
  const bool jumped_back =
      not_after && static_cast<double>(*state_.last_t_ns - s.t_ns) * 1e-9 > params_.max_gap_s;
  diag_.rejected = !sample_plausible(s, coeffs_) || (not_after && !jumped_back);
  if (diag_.rejected) {
    ++diag_.rejected_samples;
    return;
  }
  if (jumped_back) restart_segment();
  diag_.saturated = s.saturated;
  if (s.saturated) ++diag_.saturated_samples;
  double dt = 0.0;
  if (state_.last_t_ns) {
    dt = static_cast<double>(s.t_ns - *state_.last_t_ns) * 1e-9;
    if (dt > params_.max_gap_s) {
      restart_segment();
      dt = 0.0;
    } else {
      track_period(dt);
    }
  }
  state_.last_t_ns = s.t_ns;
  ++diag_.samples;
  const bool have_mag = params_.use_mag && s.mag && squared_norm(*s.mag) > 0.0;
  if (!params_.use_mag) diag_.mag_used = false;

  if (!state_.tilt_initialised) {
    diag_.accel_rejected = s.saturated || !(squared_norm(s.accel) > 0.0);
    if (diag_.accel_rejected) return;
    initialise(s);
    if (have_mag) {
      state_.last_mag_t_ns = s.t_ns;
      initialise_heading(rotate(state_.q_corr, state_.mag_cal.apply(*s.mag, {})));
    } else if (state_.carried_yaw_rad) {
      const double yaw = to_euler(state_.q_corr).yaw;
      state_.q_corr = normalized(from_rotation_vector({0.0, 0.0, *state_.carried_yaw_rad - yaw}) *
                                 state_.q_corr);
    }
    state_.carried_yaw_rad.reset();
    state_.q = state_.q_corr;
    diag_.rest = false;
    diag_.gyro_bias = state_.gyro_bias;
    return;
  }

  state_.q_gyro = integrate(state_.q_gyro, s.gyro - state_.gyro_bias, dt);
  state_.time_since_init_s += dt;
  state_.uncertainty_pending_s += dt;
  state_.last_rate = s.gyro - state_.gyro_bias;
  state_.window_rotation += dt * state_.last_rate;

  const bool rest = state_.rest.update(coeffs_.rest, s.gyro, s.accel, dt);
  diag_.rest = rest;
  if (rest) {
    state_.gyro_bias += coeffs_.bias_rest_alpha * (state_.rest.gyro_lp - state_.gyro_bias);
    if (params_.track_uncertainty) {
      state_.tilt_error.learn_bias(coeffs_.bias_rest_alpha, coeffs_.bias_rest_noise_var);
      state_.heading_error.learn_bias(coeffs_.bias_rest_alpha, coeffs_.bias_rest_noise_var);
    }
  }

  if (s.saturated) {
    // The true specific force is unknown (beyond the rail): count the sample as the current
    // gravity estimate, which adds no linear acceleration, rather than a velocity change that
    // never happened and that the low-pass would hold for seconds.
    state_.accel_sum += gravity_in_inertial();
  } else {
    const Vec3 accel = aided_accel(s, dt);
    const Vec3 accel_i = rotate(state_.q_gyro, accel);
    diag_.vehicle_held =
        params_.vehicle && state_.time_since_init_s >= params_.init_duration_s &&
        state_.vehicle_gate.hold(rotate(state_.q_corr, accel_i), coeffs_.vehicle_tan_gate,
                                 coeffs_.vehicle_gate_growth, coeffs_.vehicle_gate_relax, dt);
    if (diag_.vehicle_held) {
      // As a saturated sample: no evidence about tilt, so it adds none.
      state_.accel_sum += gravity_in_inertial();
    } else {
      state_.accel_sum += accel_i;
      // (|a|² − g²) / 2g is the norm deviation |a| − g to first order, without a square root.
      const double dev = (squared_norm(accel) - coeffs_.gravity_sq) * coeffs_.half_inv_gravity;
      state_.accel_dev_sum += dev * dev * coeffs_.accel_weight_inv_sq +
                              state_.rest.accel_dev_sq * coeffs_.accel_rate_weight_inv_sq;
    }
  }
  if (have_mag) {
    state_.mag_latest = *s.mag;
    state_.mag_latest_rate = state_.last_rate;
    state_.mag_latest_q_gyro = state_.q_gyro;
    state_.mag_pending = true;
  }
  if (++state_.window_n >= coeffs_.window) correct(s.t_ns, s.gyro);

  state_.q = state_.q_corr * state_.q_gyro;
  diag_.gyro_bias = state_.gyro_bias;
  diag_.period_s = state_.period_s;
}

}  // namespace quatd::fusion
