// SPDX-License-Identifier: MIT
#include "quatd/daemon/pipeline.hpp"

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
  const std::uint64_t rejected_before = filter_.diagnostics().rejected_samples;
  filter_.update(s.imu());
  const auto& d = filter_.diagnostics();
  Snapshot snap;
  snap.seq = next_seq_++;
  snap.raw = raw;
  const fusion::Quaternion q = filter_.orientation();
  const bool tared = !(tare_ == fusion::Quaternion::identity());
  snap.q = tared ? fusion::normalized(q * tare_) : q;
  const bool rejected = d.rejected_samples != rejected_before;
  const fusion::Params& p = filter_.params();
  snap.flags = flags_from(d, rejected, s.mag.has_value(), p.use_mag);
  snap.flags |= validity_.update({s.t_ns, &d, &filter_.state(), &p, s.mag.has_value()});
  snap.flags |= event_flags(raw.flags);
  events_.saturated += (raw.flags & drivers::kSampleSaturated) ? 1 : 0;
  events_.after_gap += (raw.flags & drivers::kSampleAfterGap) ? 1 : 0;
  events_.time_estimated += (raw.flags & drivers::kSampleTimeEstimated) ? 1 : 0;

  // The tared body frame B' has q_out = q ⊗ tare, so v_B' = tare* ⊗ v_S ⊗ tare.
  const fusion::Vec3 w_sensor = s.gyro - d.gyro_bias;
  snap.rate = tared ? fusion::rotate(fusion::conjugate(tare_), w_sensor) : w_sensor;
  snap.lin_acc_enu = fusion::rotate(q, s.accel) - fusion::Vec3{0.0, 0.0, p.gravity_m_s2};
  snap.lin_acc_body = fusion::rotate(fusion::conjugate(snap.q), snap.lin_acc_enu);
  if (realtime_offset_ns_) snap.utc_ns = raw.t_ns + *realtime_offset_ns_;
  last_ = snap;
  return *last_;
}

void Pipeline::reconfigure(const Calibration& calibration, const fusion::Params& params) noexcept {
  calibration_ = calibration;
  filter_.set_params(params);
}

void Pipeline::set_heading_deg(double deg) noexcept {
  filter_.set_heading(deg * std::numbers::pi / 180.0);
}

void Pipeline::tare() noexcept {
  tare_ = fusion::conjugate(filter_.orientation());
}

}  // namespace quatd::daemon
