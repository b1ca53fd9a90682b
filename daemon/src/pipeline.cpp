// SPDX-License-Identifier: MIT
#include "quatd/daemon/pipeline.hpp"

#include <cmath>
#include <numbers>

#include "quatd/client/binary_frame.hpp"

namespace quatd::daemon {

std::uint16_t flags_from(const fusion::Diagnostics& d, bool rejected, bool had_mag,
                         bool use_mag) noexcept {
  using namespace quatd::client;
  std::uint16_t f = 0;
  if (d.initialising) f |= kFlagInitializing;
  if (d.rest) f |= kFlagRest;
  if (d.accel_rejected) f |= kFlagAccelRejected;
  if (d.mag_rejected) f |= kFlagMagRejected;
  // Heading is only meaningful when tied to north; a controller must know when it is not.
  if (!d.mag_used || !had_mag || !use_mag) f |= kFlagNoMag;
  if (rejected) f |= kFlagRejected;
  return f;
}

std::uint16_t event_flags(std::uint32_t sample_flags) noexcept {
  using namespace quatd::client;
  std::uint16_t f = 0;
  if (sample_flags & drivers::kSampleSaturated) f |= kFlagSaturated;
  if (sample_flags & drivers::kSampleAfterGap) f |= kFlagAfterGap;
  if (sample_flags & drivers::kSampleTimeEstimated) f |= kFlagTimeEstimated;
  return f;
}

Pipeline::Pipeline(const Calibration& calibration, const fusion::Params& params)
    : calibration_(calibration), filter_(params) {}

const Snapshot& Pipeline::process(const drivers::Sample& raw) noexcept {
  const drivers::Sample s = calibration_.apply(raw);
  if (raw.flags & drivers::kSampleNewSegment) filter_.restart_segment();
  const std::uint64_t rejected_before = filter_.diagnostics().rejected_samples;
  fusion::ImuSample imu = s.imu();
  if (aid_) {
    if (!aid_->since_ns) aid_->since_ns = imu.t_ns;
    if (imu.t_ns - *aid_->since_ns > kAidHoldNs) {
      aid_.reset();  // stale: the client stopped sending
    } else if (!imu.speed_m_s) {
      imu.speed_m_s = aid_->speed_m_s;
    }
  }
  filter_.update(imu);
  const auto& d = filter_.diagnostics();
  if (d.rest) rest_s_ += d.period_s;
  Snapshot snap;
  snap.seq = next_seq_++;
  snap.raw = raw;
  const fusion::Quaternion q = untared();
  const bool tared = tare_.has_value();
  snap.tared = tared;
  snap.q = tared ? fusion::normalized(q * fusion::conjugate(*tare_)) : q;
  const bool rejected = d.rejected_samples != rejected_before;
  const fusion::Params& p = filter_.params();
  snap.flags = flags_from(d, rejected, s.mag.has_value(), p.use_mag);
  snap.flags |= validity_.update({s.t_ns, &d, &filter_.state(), &p, s.mag.has_value()});
  snap.flags |= event_flags(raw.flags);
  events_.saturated += (raw.flags & drivers::kSampleSaturated) ? 1 : 0;
  events_.after_gap += (raw.flags & drivers::kSampleAfterGap) ? 1 : 0;
  events_.time_estimated += (raw.flags & drivers::kSampleTimeEstimated) ? 1 : 0;

  // The tared body frame B' has q_out = q ⊗ tare*, so v_B' = tare ⊗ v_S ⊗ tare* (in ENU; a
  // client's frame F turns it further by c_F, protocol.cpp).
  const fusion::Vec3 w_sensor = s.gyro - d.gyro_bias;
  snap.rate = tared ? fusion::rotate(*tare_, w_sensor) : w_sensor;
  snap.lin_acc_enu = fusion::rotate(q, s.accel) - fusion::Vec3{0.0, 0.0, p.gravity_m_s2};
  snap.lin_acc_body = fusion::rotate(fusion::conjugate(snap.q), snap.lin_acc_enu);
  if (realtime_offset_ns_) snap.utc_ns = raw.t_ns + *realtime_offset_ns_;
  snap.uncertainty = filter_.uncertainty();
  last_ = snap;
  return *last_;
}

void Pipeline::reconfigure(const Calibration& calibration, const fusion::Params& params) noexcept {
  // A new mounting turns the body frame the filter works in; turned with it, the filter goes
  // on without converging to the new frame over seconds.
  if (!(calibration.mounting == calibration_.mounting))
    filter_.rotate_body(calibration_.mounting * fusion::conjugate(calibration.mounting));
  calibration_ = calibration;
  filter_.set_params(params);
}

fusion::Quaternion Pipeline::untared() const noexcept {
  fusion::Quaternion q = filter_.orientation();
  // The filter's north is magnetic north once its heading is tied to the field; declination D
  // east of true north puts magnetic north at −D about ENU z from true north.
  if (declination_rad_ != 0.0 && filter_.params().use_mag && filter_.state().heading_initialised)
    q = fusion::from_axis_angle({0, 0, 1}, -declination_rad_) * q;
  if (heading_offset_ != fusion::Quaternion::identity()) q = heading_offset_ * q;
  // Untouched when nothing was applied: records stay bit-identical to the filter's output
  // (and to quatctl fuse's).
  return q == filter_.orientation() ? q : fusion::normalized(q);
}

void Pipeline::set_declination_deg(double deg) noexcept {
  declination_rad_ = deg * std::numbers::pi / 180.0;
}

void Pipeline::reset() noexcept {
  filter_.reset();
  tare_.reset();
  heading_offset_ = fusion::Quaternion::identity();
}

void Pipeline::set_heading_deg(double deg, EarthFrame f) noexcept {
  const double now = fusion::to_euler(orientation_in(f, untared())).yaw;
  double delta = deg * std::numbers::pi / 180.0 - now;
  delta = std::remainder(delta, 2.0 * std::numbers::pi);
  heading_offset_ = fusion::normalized(heading_turn_in(f, delta) * heading_offset_);
}

double Pipeline::heading_offset_rad() const noexcept {
  return std::remainder(2.0 * std::atan2(heading_offset_.z, heading_offset_.w),
                        2.0 * std::numbers::pi);
}

void Pipeline::set_speed(double speed_m_s) noexcept {
  // Counted from the next sample, in sample time: a replay paced faster than real time holds
  // it for the same stretch of data.
  aid_ = Aid{speed_m_s, std::nullopt};
}

void Pipeline::tare() noexcept {
  tare_ = untared();
}

}  // namespace quatd::daemon
