// SPDX-License-Identifier: MIT
#include "quatd/daemon/deadline_timer.hpp"

#include <sys/timerfd.h>
#include <unistd.h>

#include "quatd/daemon/listeners.hpp"

namespace quatd::daemon {

void set_timerfd(int fd, std::int64_t at_ns, std::int64_t period_ns) {
  itimerspec its{};
  // An absolute time of 0 would disarm the timer: "now or earlier" becomes 1 ns.
  const std::int64_t at = at_ns > 0 ? at_ns : 1;
  its.it_value.tv_sec = at / 1'000'000'000;
  its.it_value.tv_nsec = at % 1'000'000'000;
  its.it_interval.tv_sec = period_ns / 1'000'000'000;
  its.it_interval.tv_nsec = period_ns % 1'000'000'000;
  ::timerfd_settime(fd, TFD_TIMER_ABSTIME, &its, nullptr);
}

DeadlineTimer::DeadlineTimer()
    : fd_(::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC)) {
  if (!fd_.valid()) throw RuntimeError("timerfd_create failed");
}

void DeadlineTimer::request(std::int64_t at_ns) {
  if (armed_ns_ && *armed_ns_ <= at_ns) return;
  set_timerfd(fd_.get(), at_ns, 0);
  armed_ns_ = at_ns;
  ++sets_;
}

void DeadlineTimer::expired() noexcept {
  // One read resets a timerfd's expiry count; a second would only fail with EAGAIN.
  std::uint64_t count = 0;
  [[maybe_unused]] const auto n = ::read(fd_.get(), &count, sizeof(count));
  armed_ns_.reset();
}

void DeadlineTimer::disarm() noexcept {
  if (!armed_ns_) return;
  const itimerspec off{};
  ::timerfd_settime(fd_.get(), 0, &off, nullptr);
  armed_ns_.reset();
}

}  // namespace quatd::daemon
