// SPDX-License-Identifier: MIT
// The period is computed in double and bounded before it becomes an integer, and the grid
// arithmetic saturates: a tiny rate or a time near the end of the clock must not overflow
// (signed overflow is undefined behaviour, and once made every sample pass).
#include "quatd/daemon/decimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "quatd/daemon/protocol.hpp"

namespace quatd::daemon {
namespace {

constexpr double kMaxPeriodNs = 1e9 / kMinWatchRateHz;

std::int64_t period_for(double rate_hz) noexcept {
  if (!(rate_hz > 0.0)) return 0;  // also NaN
  const double p = 1e9 / rate_hz;  // +inf for a denormal rate
  return static_cast<std::int64_t>(std::llround(std::max(1.0, std::min(p, kMaxPeriodNs))));
}

std::int64_t saturating_add(std::int64_t a, std::int64_t b) noexcept {
  std::int64_t r = 0;
  if (!__builtin_add_overflow(a, b, &r)) return r;
  return b > 0 ? std::numeric_limits<std::int64_t>::max()
               : std::numeric_limits<std::int64_t>::min();
}

}  // namespace

Decimator::Decimator(double rate_hz) noexcept : period_ns_(period_for(rate_hz)) {}

bool Decimator::accept(std::int64_t t_ns) noexcept {
  if (period_ns_ == 0) return true;
  if (next_ns_) {
    const std::int64_t early = saturating_add(*next_ns_, -2 * period_ns_);
    if (t_ns < *next_ns_ && t_ns >= early) return false;
    // A due sample on the grid moves it one period on; time going back or a sample more than a
    // period late (a gap, a replay loop) restarts it, so a gap does not cause a burst.
    if (t_ns >= early && t_ns < saturating_add(*next_ns_, period_ns_)) {
      next_ns_ = saturating_add(*next_ns_, period_ns_);
      return true;
    }
  }
  next_ns_ = saturating_add(t_ns, period_ns_);
  return true;
}

}  // namespace quatd::daemon
