// SPDX-License-Identifier: MIT
// Noise, bias walk and the rest are applied in a fixed order with a fixed number of random
// draws per reading, so one seed gives the same log on every run.
#include "quatd/sim/sensor_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace quatd::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kG = 9.80665;

}  // namespace

SensorModel SensorModel::consumer_mems() noexcept {
  SensorModel m;
  m.gyro.noise_density = 0.008 * kDeg;                   // rad/s/√Hz
  m.gyro.bias = {0.3 * kDeg, -0.2 * kDeg, 0.15 * kDeg};  // rad/s
  m.gyro.bias_walk = 0.002 * kDeg;                       // rad/s/√s
  m.gyro.scale_error = {0.003, -0.002, 0.004};
  m.gyro.misalignment_rad = {1e-3, -5e-4, 8e-4};
  m.gyro.lsb = 2000.0 / 32768.0 * kDeg;
  m.gyro.range = 2000.0 * kDeg;

  m.accel.noise_density = 180e-6 * kG;  // m/s²/√Hz
  m.accel.bias = {0.04, -0.03, 0.06};   // m/s²
  m.accel.bias_walk = 2e-4;             // m/s²/√s
  m.accel.scale_error = {0.004, -0.003, 0.002};
  m.accel.misalignment_rad = {1e-3, 5e-4, -7e-4};
  m.accel.lsb = 16.0 * kG / 32768.0;
  m.accel.range = 16.0 * kG;

  m.mag.noise_density = 0.03;     // µT/√Hz: 0.3 µT RMS at 100 Hz
  m.mag.bias = {4.0, -2.5, 3.0};  // µT, a small residual hard-iron offset
  m.mag.scale_error = {0.01, -0.008, 0.005};
  m.mag.misalignment_rad = {2e-3, -1e-3, 1.5e-3};
  m.mag.lsb = 0.15;
  m.mag.range = 4900.0;

  m.jitter_s = 20e-6;
  return m;
}

ChannelSimulator::ChannelSimulator(const ChannelModel& model) noexcept
    : model_(model), bias_(model.bias) {
  const fusion::Vec3& m = model.misalignment_rad;
  const fusion::Mat3 misalign = fusion::Mat3::from_rows({1, 0, 0}, {m.x, 1, 0}, {m.y, m.z, 1});
  transfer_ =
      misalign * fusion::Mat3::diagonal(fusion::Vec3{1, 1, 1} + model.scale_error) * model.matrix;
}

fusion::Vec3 ChannelSimulator::read(const fusion::Vec3& truth, double dt_s, double rate_hz,
                                    std::mt19937_64& rng, bool& saturated) noexcept {
  if (model_.bias_walk > 0.0 && dt_s > 0.0) {
    const double s = model_.bias_walk * std::sqrt(dt_s);
    bias_ += fusion::Vec3{s * normal_(rng), s * normal_(rng), s * normal_(rng)};
  }
  fusion::Vec3 v = transfer_ * truth + bias_;
  if (model_.noise_density > 0.0) {
    const double s = model_.noise_density * std::sqrt(rate_hz);
    v += fusion::Vec3{s * normal_(rng), s * normal_(rng), s * normal_(rng)};
  }
  for (double* c : {&v.x, &v.y, &v.z}) {
    if (model_.range > 0.0 && std::abs(*c) > model_.range) {
      *c = std::clamp(*c, -model_.range, model_.range);
      saturated = true;
    }
    if (model_.lsb > 0.0) *c = std::round(*c / model_.lsb) * model_.lsb;
  }
  return v;
}

}  // namespace quatd::sim
