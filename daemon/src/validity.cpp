// SPDX-License-Identifier: MIT
// Each state flag is entered and left on evidence that lasts (times in ValidityTimes), so a
// single rejected window neither makes a good heading invalid nor a disturbed one valid.
#include "quatd/daemon/validity.hpp"

#include <algorithm>

#include "quatd/client/binary_frame.hpp"

namespace quatd::daemon {
namespace {

double seconds(std::int64_t ns) noexcept {
  return static_cast<double>(ns) * 1e-9;
}

}  // namespace

std::uint16_t ValidityTracker::update(const ValidityInput& in) noexcept {
  using namespace quatd::client;
  const fusion::Diagnostics& d = *in.diag;
  const fusion::State& s = *in.state;
  const fusion::Params& p = *in.params;
  if (d.reinitialisations != reinitialisations_) {
    // A new start: what was known about the field's disturbance belongs to the old one.
    reinitialisations_ = d.reinitialisations;
    mag_disturbed_ = false;
    last_mag_used_ns_.reset();
  }
  const double dt = prev_t_ns_ && in.t_ns > *prev_t_ns_ ? seconds(in.t_ns - *prev_t_ns_) : 0.0;
  prev_t_ns_ = in.t_ns;
  if (in.had_mag && !d.rejected) last_mag_ns_ = in.t_ns;
  // The filter's verdict holds from one correction window to the next, also across samples
  // without a magnetometer reading (a slower magnetometer).
  if (!d.rejected && d.mag_used && !d.mag_rejected) last_mag_used_ns_ = in.t_ns;

  const bool mode_6d =
      !p.use_mag || !last_mag_ns_ || seconds(in.t_ns - *last_mag_ns_) > times_.no_mag_after_s;
  if (mode_6d) {
    mag_disturbed_ = false;
  } else if (!mag_disturbed_) {
    const std::int64_t since = last_mag_used_ns_ ? *last_mag_used_ns_ : in.t_ns;
    if (s.heading_initialised && seconds(in.t_ns - since) >= times_.mag_disturbed_after_s) {
      mag_disturbed_ = true;
      used_since_disturbed_s_ = 0.0;
    }
  } else if (last_mag_used_ns_ && *last_mag_used_ns_ == in.t_ns) {
    used_since_disturbed_s_ += dt;
    if (used_since_disturbed_s_ >= times_.mag_recovered_after_s) mag_disturbed_ = false;
  }
  // The heading's fast start (a running mean over the first tau_mag_s of used samples) is
  // still settling before then.
  const bool heading_initializing =
      !mode_6d && (!s.heading_initialised || s.time_since_heading_init_s < p.tau_mag_s);

  std::uint16_t f = 0;
  const bool attitude_valid = !d.initialising;
  if (attitude_valid) f |= kFlagAttitudeValid;
  if (mode_6d) f |= kFlagMode6d;
  if (mag_disturbed_) f |= kFlagMagDisturbed;
  if (heading_initializing) f |= kFlagHeadingInitializing;
  if (attitude_valid && !mode_6d && !mag_disturbed_ && !heading_initializing)
    f |= kFlagHeadingValid;
  count_changes(f);
  flags_ = f;
  return f;
}

void ValidityTracker::count_changes(std::uint16_t now) noexcept {
  using namespace quatd::client;
  if (first_) {
    first_ = false;
    return;
  }
  const std::uint16_t changed = now ^ flags_;
  changes_.attitude_valid += (changed & kFlagAttitudeValid) ? 1 : 0;
  changes_.heading_valid += (changed & kFlagHeadingValid) ? 1 : 0;
  changes_.mag_disturbed += (changed & kFlagMagDisturbed) ? 1 : 0;
  changes_.mode_6d += (changed & kFlagMode6d) ? 1 : 0;
  changes_.heading_initializing += (changed & kFlagHeadingInitializing) ? 1 : 0;
}

}  // namespace quatd::daemon
