// SPDX-License-Identifier: MIT
#include "quatd/daemon/log_limiter.hpp"

namespace quatd::daemon {

std::optional<std::uint64_t> LogLimiter::admit(std::int64_t now_ns) noexcept {
  if (last_ns_ && now_ns - *last_ns_ < interval_ns_) {
    ++suppressed_;
    return std::nullopt;
  }
  last_ns_ = now_ns;
  const std::uint64_t n = suppressed_;
  suppressed_ = 0;
  return n;
}

}  // namespace quatd::daemon
