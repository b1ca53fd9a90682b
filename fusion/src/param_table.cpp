// SPDX-License-Identifier: MIT
// The ranges keep a parameter where the filter's maths holds (time constants above zero,
// fractions below one, angles within a half turn) and are otherwise wide: a user with an
// unusual sensor must be able to set what its datasheet says.
#include "quatd/fusion/param_table.hpp"

#include <array>
#include <charconv>
#include <cmath>

#include <fmt/format.h>

namespace quatd::fusion {
namespace {

constexpr ParamSpec number(std::string_view key, double Params::*member, double min, double max) {
  return ParamSpec{key, member, nullptr, min, max};
}
constexpr ParamSpec flag(std::string_view key, bool Params::*member) {
  return ParamSpec{key, nullptr, member, 0.0, 0.0};
}

constexpr auto kSpecs = std::to_array<ParamSpec>({
    number("tau_acc_s", &Params::tau_acc_s, 0.001, 1e6),
    number("tau_mag_s", &Params::tau_mag_s, 0.001, 1e6),
    flag("use_mag", &Params::use_mag),
    number("max_gap_s", &Params::max_gap_s, 0.0001, 3600.0),
    number("init_duration_s", &Params::init_duration_s, 0.0, 3600.0),
    number("gravity_m_s2", &Params::gravity_m_s2, 1.0, 100.0),
    number("accel_weight_scale_m_s2", &Params::accel_weight_scale_m_s2, 0.0, 1000.0),
    number("accel_rate_weight_scale_m_s2", &Params::accel_rate_weight_scale_m_s2, 0.0, 1000.0),
    number("rest_gyro_deg_s", &Params::rest_gyro_deg_s, 0.0, 1000.0),
    number("rest_accel_m_s2", &Params::rest_accel_m_s2, 0.0, 100.0),
    number("rest_min_s", &Params::rest_min_s, 0.0, 3600.0),
    number("rest_filter_tau_s", &Params::rest_filter_tau_s, 0.001, 3600.0),
    number("tau_bias_rest_s", &Params::tau_bias_rest_s, 0.001, 1e6),
    number("tau_bias_motion_s", &Params::tau_bias_motion_s, 0.0, 1e7),
    number("bias_max_deg_s", &Params::bias_max_deg_s, 0.0, 100.0),
    number("max_accel_m_s2", &Params::max_accel_m_s2, 1.0, 1e6),
    number("max_gyro_deg_s", &Params::max_gyro_deg_s, 1.0, 1e6),
    number("max_mag_uT", &Params::max_mag_uT, 1.0, 1e7),
    number("mag_norm_tolerance", &Params::mag_norm_tolerance, 0.0, 10.0),
    number("mag_dip_tolerance_deg", &Params::mag_dip_tolerance_deg, 0.0, 180.0),
    number("mag_ref_tau_s", &Params::mag_ref_tau_s, 0.001, 1e6),
    number("mag_new_ref_s", &Params::mag_new_ref_s, 0.0, 1e6),
    number("mag_new_ref_min_gyro_deg_s", &Params::mag_new_ref_min_gyro_deg_s, 0.0, 10000.0),
    number("tau_mag_recovery_s", &Params::tau_mag_recovery_s, 0.001, 1e6),
    number("mag_recovery_max_s", &Params::mag_recovery_max_s, 0.0, 1e6),
    // The daemon's key since before the table; the member keeps its older name.
    flag("online_calibration", &Params::mag_calibration),
    flag("mag_calibration_soft_iron", &Params::mag_calibration_soft_iron),
    number("mag_cal_pair_deg", &Params::mag_cal_pair_deg, 1.0, 180.0),
    number("mag_cal_pair_max_s", &Params::mag_cal_pair_max_s, 0.01, 60.0),
    number("mag_cal_memory_pairs", &Params::mag_cal_memory_pairs, 10.0, 1e7),
    number("mag_cal_hard_iron_prior_uT", &Params::mag_cal_hard_iron_prior_uT, 0.01, 1e4),
    number("mag_cal_soft_iron_prior", &Params::mag_cal_soft_iron_prior, 1e-4, 10.0),
    number("mag_cal_lag_prior_s", &Params::mag_cal_lag_prior_s, 1e-5, 1.0),
    number("mag_cal_apply_sd_uT", &Params::mag_cal_apply_sd_uT, 0.001, 1000.0),
    number("mag_cal_solve_interval_s", &Params::mag_cal_solve_interval_s, 0.0, 60.0),
    flag("vehicle", &Params::vehicle),
    number("vehicle_gate_deg", &Params::vehicle_gate_deg, 0.0, 90.0),
    number("vehicle_gate_growth_deg_s", &Params::vehicle_gate_growth_deg_s, 0.0, 100.0),
    number("speed_tau_s", &Params::speed_tau_s, 0.001, 60.0),
    number("max_speed_m_s", &Params::max_speed_m_s, 0.0, 10000.0),
    number("correction_rate_hz", &Params::correction_rate_hz, 0.1, 1e6),
    flag("track_uncertainty", &Params::track_uncertainty),
    number("gyro_noise_density", &Params::gyro_noise_density, 0.0, 1.0),
    number("gyro_random_walk", &Params::gyro_random_walk, 0.0, 1.0),
    number("accel_noise_density", &Params::accel_noise_density, 0.0, 10.0),
    number("accel_bias_residual_m_s2", &Params::accel_bias_residual_m_s2, 0.0, 10.0),
    number("mag_noise_uT", &Params::mag_noise_uT, 0.0, 1000.0),
    number("mag_bias_residual_uT", &Params::mag_bias_residual_uT, 0.0, 1000.0),
    number("gyro_scale_error", &Params::gyro_scale_error, 0.0, 1.0),
    number("mag_lag_uncertainty_s", &Params::mag_lag_uncertainty_s, 0.0, 1.0),
    number("timestamp_uncertainty_s", &Params::timestamp_uncertainty_s, -1.0, 1.0),
    number("gyro_bias_prior_deg_s", &Params::gyro_bias_prior_deg_s, 0.0, 100.0),
    number("period_tolerance", &Params::period_tolerance, 0.001, 1.0),
});

}  // namespace

std::span<const ParamSpec> param_specs() noexcept {
  return kSpecs;
}

const ParamSpec* find_param(std::string_view key) noexcept {
  for (const auto& s : kSpecs)
    if (s.key == key) return &s;
  return nullptr;
}

std::optional<std::string> set_param(Params& p, std::string_view key, std::string_view value) {
  const ParamSpec* spec = find_param(key);
  if (!spec) return fmt::format("{}: no such filter parameter", key);
  if (spec->flag) {
    if (value != "true" && value != "false")
      return fmt::format("{}: '{}' is not true or false", key, value);
    p.*spec->flag = value == "true";
    return std::nullopt;
  }
  double v = 0.0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
  if (value.empty() || ec != std::errc() || end != value.data() + value.size() || !std::isfinite(v))
    return fmt::format("{}: '{}' is not a number", key, value);
  if (v < spec->min || v > spec->max)
    return fmt::format("{}: {} is out of range [{}, {}]", key, v, spec->min, spec->max);
  p.*spec->number = v;
  return std::nullopt;
}

}  // namespace quatd::fusion
