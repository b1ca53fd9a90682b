// SPDX-License-Identifier: MIT
// A small generator of IMU samples with exact truth for the filter tests: the body rate is
// held constant over each sample interval, so the true orientation follows integrate() exactly
// and the accelerometer and magnetometer are the earth vectors seen from that orientation.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>

#include "quatd/fusion/imu_sample.hpp"
#include "quatd/fusion/quaternion.hpp"

namespace quatd::fusion::testing {

constexpr double kGravity = 9.81;
/// A Berlin-like field in ENU, µT: 19 north, 45 down (dip ≈ 67°).
constexpr Vec3 kEarthField{0.0, 19.0, -45.0};

struct SynthSample {
  ImuSample imu;
  Quaternion truth;  ///< sensor → earth after this sample
};

class ImuSynth {
 public:
  explicit ImuSynth(const Quaternion& start, double rate_hz = 200.0)
      : q_(start), period_ns_(std::llround(1e9 / rate_hz)) {}

  Vec3 gyro_bias;           ///< added to every gyro reading, rad/s
  Vec3 linear_accel_earth;  ///< body acceleration in the earth frame for the next samples, m/s²
  Vec3 field_earth = kEarthField;
  bool with_mag = true;
  int mag_every = 1;  ///< a magnetometer reading every this many samples
  std::int64_t period_ns() const { return period_ns_; }

  /// One sample after turning at body rate `omega` (rad/s) for `dt_ns` (default one period).
  SynthSample step(const Vec3& omega, std::optional<std::int64_t> dt_ns = std::nullopt) {
    const std::int64_t d = dt_ns.value_or(period_ns_);
    t_ns_ += d;
    q_ = integrate(q_, omega, static_cast<double>(d) * 1e-9);
    const Quaternion inv = conjugate(q_);
    SynthSample s;
    s.truth = q_;
    s.imu.t_ns = t_ns_;
    s.imu.gyro = omega + gyro_bias;
    s.imu.accel = rotate(inv, Vec3{0.0, 0.0, kGravity} + linear_accel_earth);
    if (with_mag && (count_++ % mag_every) == 0) s.imu.mag = rotate(inv, field_earth);
    return s;
  }
  /// The first sample, at rest at the start orientation.
  SynthSample first() { return step({}, 0); }

  const Quaternion& truth() const { return q_; }
  std::int64_t t_ns() const { return t_ns_; }

 private:
  Quaternion q_;
  std::int64_t period_ns_;
  std::int64_t t_ns_ = 1'000'000'000;
  std::int64_t count_ = 0;
};

}  // namespace quatd::fusion::testing
