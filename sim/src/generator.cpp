// SPDX-License-Identifier: MIT
// The truth is advanced sample by sample with the same exact step a filter uses for the gyro,
// over the same integer-ns intervals the log will carry; so the truth is defined by the
// generated rates, not by a closed form it would only approximate. Random numbers are drawn
// in a fixed order per slot (dropped or not), so a seed fixes the whole log.
#include "quatd/sim/generator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace quatd::sim {
namespace {

std::mt19937_64 make_rng(std::uint64_t seed) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    0x73656eu};
  return std::mt19937_64(seq);
}

}  // namespace

Generator::Generator(const SimConfig& config)
    : config_(config),
      motion_(make_motion(config.motion, config.motion_params, config.seed)),
      rng_(make_rng(config.seed)),
      gyro_(config.sensors.gyro),
      accel_(config.sensors.accel),
      mag_(config.sensors.mag) {
  if (!(config_.rate_hz > 0.0) || !std::isfinite(config_.rate_hz) || config_.rate_hz > 1e6) {
    throw std::invalid_argument(fmt::format("rate {} Hz: must be in (0, 1e6]", config_.rate_hz));
  }
  if (config_.duration_s) {
    if (!(*config_.duration_s >= 0.0) || !std::isfinite(*config_.duration_s)) {
      throw std::invalid_argument(
          fmt::format("duration {} s: must be a finite number >= 0", *config_.duration_s));
    }
    slots_ = static_cast<std::uint64_t>(std::llround(*config_.duration_s * config_.rate_hz));
  }
  if (config_.mag_every == 0) throw std::invalid_argument("mag_every 0: must be >= 1");
  const double p = config_.sensors.drop_probability;
  if (!(p >= 0.0 && p < 1.0)) {
    throw std::invalid_argument(fmt::format("drop probability {}: must be in [0, 1)", p));
  }
  const auto& f = config_.sensors.faults;
  if (f.gyro_stuck_axis > 2) throw std::invalid_argument("gyro stuck axis: must be x, y or z");
  if (f.dropout_start_s >= 0.0 && !(f.dropout_end_s >= f.dropout_start_s)) {
    throw std::invalid_argument("dropout: the end must not be before the start");
  }
  if (!(config_.sensors.jitter_s >= 0.0)) {
    throw std::invalid_argument(fmt::format("jitter {} s: must be >= 0", config_.sensors.jitter_s));
  }
  restart();
}

void Generator::restart() {
  rng_ = make_rng(config_.seed);
  gyro_ = ChannelSimulator(config_.sensors.gyro);
  accel_ = ChannelSimulator(config_.sensors.accel);
  mag_ = ChannelSimulator(config_.sensors.mag);
  k_ = 0;
  last_t_ns_ = 0;
  q_ = motion_->initial();
  dropped_ = 0;
  stuck_value_.reset();
}

std::optional<SimSample> Generator::next() {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double period_s = 1.0 / config_.rate_hz;
  bool after_gap = false;
  while (!slots_ || k_ < *slots_) {
    const std::uint64_t k = k_++;
    std::int64_t t_ns = std::llround(static_cast<double>(k) * 1e9 / config_.rate_hz);
    if (k > 0 && config_.sensors.jitter_s > 0.0) {
      const double j =
          std::clamp(normal(rng_) * config_.sensors.jitter_s, -0.4 * period_s, 0.4 * period_s);
      t_ns += std::llround(j * 1e9);
    }
    SimSample s;
    double dt_s = 0.0;
    if (k == 0) {
      s.omega_true = motion_->at(0.0).omega_body;
    } else {
      dt_s = static_cast<double>(t_ns - last_t_ns_) * 1e-9;
      const double mid_s = static_cast<double>(last_t_ns_ + t_ns) * 0.5e-9;
      s.omega_true = motion_->at(mid_s).omega_body;
      q_ = fusion::integrate(q_, s.omega_true, dt_s);
    }
    last_t_ns_ = t_ns;
    const double t_s = static_cast<double>(t_ns) * 1e-9;
    const Kinematics kin = motion_->at(t_s);
    s.truth = q_;
    s.accel_earth = kin.accel_earth;
    s.position_earth = kin.position_earth;
    s.speed_m_s = kin.speed_m_s;

    const fusion::Quaternion to_sensor = fusion::conjugate(q_);
    const fusion::Vec3 specific_force =
        fusion::rotate(to_sensor, fusion::Vec3{0.0, 0.0, kGravity} + kin.accel_earth);
    bool saturated = false;
    s.sample.t_ns = t_ns;
    s.sample.gyro = gyro_.read(s.omega_true, dt_s, config_.rate_hz, rng_, saturated);
    s.sample.accel = accel_.read(specific_force, dt_s, config_.rate_hz, rng_, saturated);
    if (config_.with_mag) {
      // Read (and draw noise) every sample, keep every mag_every-th: the random numbers, and so
      // the other channels, do not depend on mag_every.
      const fusion::Vec3 m =
          mag_.read(config_.field.sensor_field(t_s, q_), dt_s, config_.rate_hz, rng_, saturated);
      if (k % config_.mag_every == 0) s.sample.mag = m;
    }
    if (saturated) s.sample.flags |= drivers::kSampleSaturated;
    apply_faults(t_s, s.sample.gyro);
    const bool lost =
        config_.sensors.drop_probability > 0.0 && uniform(rng_) < config_.sensors.drop_probability;
    const auto& f = config_.sensors.faults;
    if (lost || (f.dropout_start_s >= 0.0 && t_s >= f.dropout_start_s && t_s < f.dropout_end_s)) {
      ++dropped_;
      after_gap = true;
      continue;
    }
    if (after_gap) s.sample.flags |= drivers::kSampleAfterGap;
    return s;
  }
  return std::nullopt;
}

void Generator::apply_faults(double t_s, fusion::Vec3& gyro) {
  const auto& f = config_.sensors.faults;
  if (f.gyro_bias_step_s >= 0.0 && t_s >= f.gyro_bias_step_s) gyro = gyro + f.gyro_bias_step;
  if (f.gyro_stuck_axis >= 0 && f.gyro_stuck_s >= 0.0 && t_s >= f.gyro_stuck_s) {
    double& axis = f.gyro_stuck_axis == 0 ? gyro.x : f.gyro_stuck_axis == 1 ? gyro.y : gyro.z;
    if (!stuck_value_) stuck_value_ = axis;
    axis = *stuck_value_;
  }
}

std::vector<std::string> Generator::metadata() const {
  std::vector<std::string> m;
  m.push_back(fmt::format("rate_hz={}", config_.rate_hz));
  m.push_back(fmt::format("motion={}", to_string(config_.motion)));
  m.push_back(fmt::format("seed={}", config_.seed));
  m.push_back(fmt::format("noise={}", config_.noise_name));
  if (config_.duration_s) m.push_back(fmt::format("duration_s={}", *config_.duration_s));
  if (config_.with_mag) {
    if (config_.mag_every > 1) {
      m.push_back(fmt::format("mag_rate_hz={}", config_.rate_hz / config_.mag_every));
    }
    m.push_back(fmt::format("field_ut={}", config_.field.magnitude_ut));
    m.push_back(fmt::format("inclination_deg={}", config_.field.inclination_deg));
    m.push_back(fmt::format("declination_deg={}", config_.field.declination_deg));
  }
  m.push_back("truth=qw,qx,qy,qz sensor->earth, ENU; gyro held over (t[k-1], t[k]]");
  return m;
}

}  // namespace quatd::sim
