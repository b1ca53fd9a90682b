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

Pipeline::Pipeline(const Calibration& calibration, const fusion::Params& params)
    : calibration_(calibration), filter_(params) {}

const Snapshot& Pipeline::process(const drivers::Sample& raw) noexcept {
  const drivers::Sample s = calibration_.apply(raw);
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
  Snapshot snap;
  snap.seq = next_seq_++;
  snap.raw = raw;
  const fusion::Quaternion q = filter_.orientation();
  snap.q = tare_ == fusion::Quaternion::identity() ? q : fusion::normalized(q * tare_);
  snap.flags = flags_from(d, d.rejected_samples != rejected_before, s.mag.has_value(),
                          filter_.params().use_mag);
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

void Pipeline::set_speed(double speed_m_s) noexcept {
  // Counted from the next sample, in sample time: a replay paced faster than real time holds
  // it for the same stretch of data.
  aid_ = Aid{speed_m_s, std::nullopt};
}

void Pipeline::tare() noexcept {
  tare_ = fusion::conjugate(filter_.orientation());
}

}  // namespace quatd::daemon
