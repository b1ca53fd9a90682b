// SPDX-License-Identifier: MIT
// LogLimiter: at most one line per interval for a warning that a peer or the system can make
// repeat (accept failing at the fd limit, refused connections, refused commands), so that no
// client can drive the log. The line that goes out says how many were held back before it.
#pragma once

#include <cstdint>
#include <optional>
#include <utility>

#include <spdlog/logger.h>

namespace quatd::daemon {

class LogLimiter {
 public:
  /// The interval of every repeated warning of the daemon.
  static constexpr std::int64_t kDefaultIntervalNs = 10'000'000'000;

  explicit LogLimiter(std::int64_t interval_ns = kDefaultIntervalNs) noexcept
      : interval_ns_(interval_ns) {}

  /// When a line may go out at `now_ns`: how many were suppressed since the last one;
  /// nullopt: suppress this one (it is counted).
  std::optional<std::uint64_t> admit(std::int64_t now_ns) noexcept;

 private:
  std::int64_t interval_ns_;
  std::optional<std::int64_t> last_ns_;
  std::uint64_t suppressed_ = 0;
};

/// log.warn(format, args...) through `limiter`; a line after suppressed ones ends with
/// "(N more like this suppressed)".
template <class... Args>
void warn_limited(spdlog::logger& log, LogLimiter& limiter, std::int64_t now_ns,
                  fmt::format_string<Args...> format, Args&&... args) {
  const auto suppressed = limiter.admit(now_ns);
  if (!suppressed || !log.should_log(spdlog::level::warn)) return;
  if (*suppressed == 0) {
    log.warn(format, std::forward<Args>(args)...);
  } else {
    log.warn("{} ({} more like this suppressed)", fmt::format(format, std::forward<Args>(args)...),
             *suppressed);
  }
}

}  // namespace quatd::daemon
