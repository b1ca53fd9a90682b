// SPDX-License-Identifier: MIT
// Every profile is written as a body rate ω(t) (plus, for the vehicle, a closed-form path), so
// that the generator can integrate the truth from ω exactly as a gyro-only filter would; the
// closed forms also give the linear acceleration analytically instead of by differencing.
#include "quatd/sim/motion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

namespace quatd::sim {
namespace {

using fusion::Quaternion;
using fusion::Vec3;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

Quaternion initial_orientation(const MotionParams& p) {
  return fusion::from_euler({p.yaw_deg * kDeg, p.pitch_deg * kDeg, p.roll_deg * kDeg});
}

void require(bool ok, const char* name, double value, const char* what) {
  if (!ok)
    throw std::invalid_argument(fmt::format("motion parameter {}={}: {}", name, value, what));
}

class Static final : public MotionProfile {
 public:
  explicit Static(const MotionParams& p) : q0_(initial_orientation(p)) {}
  Quaternion initial() const noexcept override { return q0_; }
  Kinematics at(double) const noexcept override { return {}; }

 private:
  Quaternion q0_;
};

class Rotation final : public MotionProfile {
 public:
  explicit Rotation(const MotionParams& p)
      : q0_(initial_orientation(p)), omega_(fusion::normalized(p.axis) * (p.rate_dps * kDeg)) {
    require(fusion::norm(p.axis) > 0.0, "axis", 0.0, "must not be the zero vector");
  }
  Quaternion initial() const noexcept override { return q0_; }
  Kinematics at(double) const noexcept override { return {omega_, {}, {}}; }

 private:
  Quaternion q0_;
  Vec3 omega_;
};

class Sine final : public MotionProfile {
 public:
  explicit Sine(const MotionParams& p)
      : q0_(initial_orientation(p)),
        w_{2 * kPi * p.frequency_hz.x, 2 * kPi * p.frequency_hz.y, 2 * kPi * p.frequency_hz.z},
        a_{p.amplitude_deg.x * kDeg, p.amplitude_deg.y * kDeg, p.amplitude_deg.z * kDeg} {
    for (const double f : {p.frequency_hz.x, p.frequency_hz.y, p.frequency_hz.z})
      require(f >= 0.0, "frequency_hz", f, "must be >= 0");
  }
  Quaternion initial() const noexcept override { return q0_; }
  Kinematics at(double t) const noexcept override {
    return {{w_.x * a_.x * std::cos(w_.x * t), w_.y * a_.y * std::cos(w_.y * t),
             w_.z * a_.z * std::cos(w_.z * t)},
            {},
            {}};
  }

 private:
  Quaternion q0_;
  Vec3 w_;  // rad/s
  Vec3 a_;  // rad
};

class Coning final : public MotionProfile {
 public:
  explicit Coning(const MotionParams& p)
      : tilt_(fusion::from_axis_angle({1, 0, 0}, p.cone_deg * kDeg)), w_(2 * kPi * p.cone_hz) {}
  Quaternion initial() const noexcept override { return tilt_; }
  // With R(t) = Rz(Ωt) B Rz(−Ωt): Rᵀ Ṙ = Ω [Rᵀ ẑ − ẑ]×, so the body rate is Ω (Rᵀ ẑ − ẑ).
  Kinematics at(double t) const noexcept override {
    const Quaternion rz = fusion::from_axis_angle({0, 0, 1}, w_ * t);
    const Quaternion q = rz * tilt_ * fusion::conjugate(rz);
    const Vec3 z_body = fusion::rotate(fusion::conjugate(q), {0, 0, 1});
    return {w_ * (z_body - Vec3{0, 0, 1}), {}, {}};
  }

 private:
  Quaternion tilt_;
  double w_;  // rad/s
};

class RandomRotation final : public MotionProfile {
 public:
  RandomRotation(const MotionParams& p, std::uint64_t seed) : q0_(initial_orientation(p)) {
    require(p.bandwidth_hz > 0.0, "bandwidth_hz", p.bandwidth_hz, "must be > 0");
    require(p.rms_dps >= 0.0, "rms_dps", p.rms_dps, "must be >= 0");
    // A stream of its own, so that the motion of a seed does not depend on the sensor model.
    std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                      0x6d6f74u};
    std::mt19937_64 rng(seq);
    std::uniform_real_distribution<double> freq(0.0, p.bandwidth_hz);
    std::uniform_real_distribution<double> phase(0.0, 2 * kPi);
    std::uniform_real_distribution<double> weight(0.5, 1.0);
    for (auto& axis : terms_) {
      double sum_sq = 0.0;
      for (auto& term : axis) {
        term.w = 2 * kPi * (p.bandwidth_hz - freq(rng));  // in (0, bandwidth]
        term.phase = phase(rng);
        term.amp = weight(rng);
        sum_sq += term.amp * term.amp / 2;  // mean square of a·cos
      }
      const double scale = p.rms_dps * kDeg / std::sqrt(sum_sq);
      for (auto& term : axis)
        term.amp *= scale;
    }
  }
  Quaternion initial() const noexcept override { return q0_; }
  Kinematics at(double t) const noexcept override {
    std::array<double, 3> w{};
    for (std::size_t i = 0; i < 3; ++i)
      for (const auto& term : terms_[i])
        w[i] += term.amp * std::cos(term.w * t + term.phase);
    return {{w[0], w[1], w[2]}, {}, {}};
  }

 private:
  struct Term {
    double w = 0, phase = 0, amp = 0;
  };
  Quaternion q0_;
  std::array<std::array<Term, 8>, 3> terms_{};
};

class Vehicle final : public MotionProfile {
 public:
  explicit Vehicle(const MotionParams& p)
      : sx_(p.size_m.x),
        sy_(p.size_m.y),
        w_(2 * kPi / p.lap_s),
        mod_(p.speed_mod),
        wm_(2 * kPi / p.speed_mod_period_s),
        va_(p.vibration_mps2),
        vw_(2 * kPi * p.vibration_hz),
        vr_(p.vibration_dps * kDeg),
        stand_(p.stand_s),
        t0_(p.pull_away_s) {
    require(p.stand_s >= 0.0, "stand_s", p.stand_s, "must be >= 0");
    require(p.pull_away_s >= 0.0, "pull_away_s", p.pull_away_s, "must be >= 0");
    require(p.lap_s > 0.0, "lap_s", p.lap_s, "must be > 0");
    require(p.speed_mod_period_s > 0.0, "speed_mod_period_s", p.speed_mod_period_s, "must be > 0");
    require(sx_ > 0.0, "size_m", sx_, "x must be > 0");
    require(sy_ >= 0.0, "size_m", sy_, "y must be >= 0");
    require(std::abs(mod_) * wm_ < w_, "speed_mod", mod_,
            "must keep the car moving forward (|speed_mod| * lap_s / speed_mod_period_s < 1)");
    require(p.vibration_hz > 0.0, "vibration_hz", p.vibration_hz, "must be > 0");
    // Along the path at φ = 0, where the car stands: P'(0) = (sx, 2 sy).
    q0_ = fusion::from_axis_angle({0, 0, 1}, std::atan2(2 * sy_, sx_));
  }
  Quaternion initial() const noexcept override { return q0_; }
  Kinematics at(double t) const noexcept override {
    const Path s = path(t);
    const double yaw_rate = s.yaw_rate;
    const double vib = std::sin(vw_ * t);
    Kinematics k;
    k.omega_body = {vr_ * std::sin(0.7 * vw_ * t), vr_ * std::sin(0.9 * vw_ * t + 1.0), yaw_rate};
    k.accel_earth = s.a + Vec3{0, 0, va_ * vib};
    k.position_earth = s.p + Vec3{0, 0, -va_ / (vw_ * vw_) * vib};
    k.speed_m_s = s.speed;
    return k;
  }

 private:
  struct Path {
    Vec3 p, v, a;
    double speed;     // along body x (negative if the car ever rolls back), m/s
    double yaw_rate;  // of the path's tangent, rad/s
  };
  // P(φ) = (sx sin φ, sy sin 2φ); ṗ = P'φ̇, p̈ = P''φ̇² + P'φ̈ (chain rule). Parked until
  // stand_s, then φ runs on u = t − stand_s less the pull-away term r(u) = φ̇₀ T₀ (1 − e^(−u/T₀))
  // (φ̇₀ the rate at u = 0 without it), so the car starts from rest and its speed approaches
  // that of the flying start with time constant T₀.
  Path path(double t) const noexcept {
    const double u = std::max(0.0, t - stand_);
    const double dphi0 = w_ + mod_ * wm_;
    const double e = t0_ > 0.0 ? std::exp(-u / t0_) : 0.0;
    const double phi = w_ * u + mod_ * std::sin(wm_ * u) - dphi0 * t0_ * (1.0 - e);
    const double dphi = t > stand_ ? w_ + mod_ * wm_ * std::cos(wm_ * u) - dphi0 * e : 0.0;
    const double ddphi =
        t > stand_ ? -mod_ * wm_ * wm_ * std::sin(wm_ * u) + (t0_ > 0.0 ? dphi0 / t0_ * e : 0.0)
                   : 0.0;
    const Vec3 p{sx_ * std::sin(phi), sy_ * std::sin(2 * phi), 0};
    const Vec3 d1{sx_ * std::cos(phi), 2 * sy_ * std::cos(2 * phi), 0};
    const Vec3 d2{-sx_ * std::sin(phi), -4 * sy_ * std::sin(2 * phi), 0};
    // The tangent P' turns at (P' × P'')_z / |P'|² per unit φ; body x stays along it even
    // while the car stands or rolls back.
    const double d1_sq = fusion::squared_norm(d1);
    const double turn = d1_sq > 0.0 ? (d1.x * d2.y - d1.y * d2.x) / d1_sq : 0.0;
    return {p, d1 * dphi, d2 * (dphi * dphi) + d1 * ddphi, std::sqrt(d1_sq) * dphi, turn * dphi};
  }

  double sx_, sy_, w_, mod_, wm_, va_, vw_, vr_, stand_, t0_;
  Quaternion q0_;
};

}  // namespace

std::string_view to_string(Motion m) noexcept {
  switch (m) {
    case Motion::kStatic:
      return "static";
    case Motion::kRotation:
      return "rotation";
    case Motion::kSine:
      return "sine";
    case Motion::kConing:
      return "coning";
    case Motion::kRandom:
      return "random";
    case Motion::kVehicle:
      return "vehicle";
  }
  return "unknown";
}

std::optional<Motion> parse_motion(std::string_view name) noexcept {
  for (const Motion m : {Motion::kStatic, Motion::kRotation, Motion::kSine, Motion::kConing,
                         Motion::kRandom, Motion::kVehicle})
    if (to_string(m) == name) return m;
  return std::nullopt;
}

std::unique_ptr<MotionProfile> make_motion(Motion motion, const MotionParams& params,
                                           std::uint64_t seed) {
  switch (motion) {
    case Motion::kStatic:
      return std::make_unique<Static>(params);
    case Motion::kRotation:
      return std::make_unique<Rotation>(params);
    case Motion::kSine:
      return std::make_unique<Sine>(params);
    case Motion::kConing:
      return std::make_unique<Coning>(params);
    case Motion::kRandom:
      return std::make_unique<RandomRotation>(params, seed);
    case Motion::kVehicle:
      return std::make_unique<Vehicle>(params);
  }
  throw std::invalid_argument("unknown motion");
}

}  // namespace quatd::sim
