// SPDX-License-Identifier: MIT
// First version of the complementary filter: exact gyro step, then a tilt correction that
// turns the estimate part of the way toward the attitude the accelerometer implies. Heading
// from the magnetometer is a rotation about the vertical only.
#include "quatd/fusion/filter.hpp"

#include <algorithm>
#include <cmath>

namespace quatd::fusion {
namespace {

constexpr Vec3 kUp{0.0, 0.0, 1.0};

bool sample_finite(const ImuSample& s) {
  return is_finite(s.gyro) && is_finite(s.accel) && (!s.mag || is_finite(*s.mag));
}

// Yaw (about earth z) of the horizontal part of an earth-frame field vector, measured so that
// a field pointing north (+y in ENU) gives 0 correction.
double heading_error(const Vec3& field_earth) {
  return std::atan2(field_earth.x, field_earth.y);
}

}  // namespace

Filter::Filter(const Params& params) : params_(params) {}

void Filter::reset() noexcept {
  const Vec3 bias = state_.gyro_bias;
  state_ = State{};
  state_.gyro_bias = bias;
  diag_.initialising = true;
  ++diag_.reinitialisations;
}

void Filter::set_heading(double yaw_rad) noexcept {
  const EulerZYX e = to_euler(state_.q);
  state_.q = normalized(from_rotation_vector({0.0, 0.0, yaw_rad - e.yaw}) * state_.q);
}

void Filter::update(const ImuSample& s) noexcept {
  if (!sample_finite(s) || (state_.last_t_ns && s.t_ns <= *state_.last_t_ns)) {
    ++diag_.rejected_samples;
    return;
  }
  double dt = 0.0;
  if (state_.last_t_ns) {
    dt = static_cast<double>(s.t_ns - *state_.last_t_ns) * 1e-9;
    if (dt > params_.max_gap_s) {
      reset();
      dt = 0.0;
    }
  }
  state_.last_t_ns = s.t_ns;
  ++diag_.samples;

  const bool have_mag = params_.use_mag && s.mag && squared_norm(*s.mag) > 0.0;
  const double acc_norm = norm(s.accel);
  if (!state_.tilt_initialised) {
    if (acc_norm <= 0.0) return;
    state_.q = from_two_vectors(s.accel, kUp);
    state_.tilt_initialised = true;
    state_.time_since_init_s = 0.0;
  } else {
    state_.q = integrate(state_.q, s.gyro - state_.gyro_bias, dt);
    state_.time_since_init_s += dt;
  }

  const bool fast = state_.time_since_init_s < params_.init_duration_s;
  diag_.initialising = fast;
  const double tau_acc = fast ? 0.2 : params_.tau_acc_s;
  const double k_acc = dt > 0.0 ? std::min(1.0, dt / tau_acc) : 1.0;

  diag_.accel_rejected = acc_norm <= 0.0;
  if (!diag_.accel_rejected) {
    const Vec3 up_est = rotate(state_.q, s.accel);
    const Quaternion corr = from_two_vectors(up_est, kUp);
    state_.q = normalized(slerp(Quaternion::identity(), corr, k_acc) * state_.q);
  }

  diag_.mag_used = false;
  diag_.mag_rejected = false;
  if (have_mag) {
    const Vec3 m_earth = rotate(state_.q, *s.mag);
    if (m_earth.x * m_earth.x + m_earth.y * m_earth.y > 0.0) {
      const double err = heading_error(m_earth);
      const double k_mag = !state_.heading_initialised
                               ? 1.0
                               : (dt > 0.0 ? std::min(1.0, dt / params_.tau_mag_s) : 0.0);
      state_.q = normalized(from_rotation_vector({0.0, 0.0, err * k_mag}) * state_.q);
      state_.heading_initialised = true;
      diag_.mag_used = true;
    }
  }
  diag_.gyro_bias = state_.gyro_bias;
}

}  // namespace quatd::fusion
