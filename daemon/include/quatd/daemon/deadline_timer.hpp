// SPDX-License-Identifier: MIT
// DeadlineTimer: a source's deadline on a timerfd that is set only when the deadline comes
// earlier than the one already armed. A source that reads its fd at 8 kHz pushes its stall
// deadline on at every sample; re-arming for each was one timerfd_settime(2) per sample. A
// later deadline instead waits for the armed expiry, whose (early, so allowed) step asks again
// and arms it: one call per stall period. Pacing is unchanged: an expiry disarms, so a source
// stepped only by its timer (a replay) has every deadline of its own armed exactly.
#pragma once

#include <cstdint>
#include <optional>

#include "quatd/daemon/event_loop.hpp"

namespace quatd::daemon {

/// Sets a timerfd (CLOCK_MONOTONIC) to expire at `at_ns` (absolute; 0 or earlier: at once),
/// then every `period_ns` (0: once).
void set_timerfd(int fd, std::int64_t at_ns, std::int64_t period_ns);

class DeadlineTimer {
 public:
  DeadlineTimer();  ///< throws RuntimeError
  [[nodiscard]] int fd() const noexcept { return fd_.get(); }
  /// The owner must run again at or before `at_ns`: arms the timer unless it is already armed
  /// to expire no later than that.
  void request(std::int64_t at_ns);
  /// Call when the fd is readable: consumes the expiry (one read) and forgets the deadline.
  void expired() noexcept;
  void disarm() noexcept;
  /// When it is armed to expire; nullopt when not armed.
  [[nodiscard]] std::optional<std::int64_t> armed_ns() const noexcept { return armed_ns_; }
  /// timerfd_settime calls made so far (tests count them).
  [[nodiscard]] std::uint64_t sets() const noexcept { return sets_; }

 private:
  Fd fd_;
  std::optional<std::int64_t> armed_ns_;
  std::uint64_t sets_ = 0;
};

}  // namespace quatd::daemon
