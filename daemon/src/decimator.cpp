// SPDX-License-Identifier: MIT
#include "quatd/daemon/decimator.hpp"

#include <cmath>

namespace quatd::daemon {

Decimator::Decimator(double rate_hz) noexcept
    : period_ns_(rate_hz > 0.0 ? static_cast<std::int64_t>(std::llround(1e9 / rate_hz)) : 0) {}

bool Decimator::accept(std::int64_t t_ns) noexcept {
  if (period_ns_ == 0) return true;
  if (next_ns_ && t_ns < *next_ns_ && t_ns >= *next_ns_ - 2 * period_ns_) return false;
  // First sample, a due sample, or time went backwards / jumped: (re)start the grid when the
  // sample is more than a period late, so a gap does not cause a burst afterwards.
  if (!next_ns_ || t_ns < *next_ns_ - 2 * period_ns_ || t_ns >= *next_ns_ + period_ns_) {
    next_ns_ = t_ns + period_ns_;
  } else {
    *next_ns_ += period_ns_;
  }
  return true;
}

}  // namespace quatd::daemon
