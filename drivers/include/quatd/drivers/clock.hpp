// SPDX-License-Identifier: MIT
// Clock: time is handed to sources, so sim and tests can run them on a clock of their own.
#pragma once

#include <time.h>

#include <cstdint>

namespace quatd::drivers {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Nanoseconds on a monotonic time line.
  [[nodiscard]] virtual std::int64_t now_ns() const noexcept = 0;
  /// Nanoseconds since 1970 on the wall clock (CLOCK_REALTIME), which may step.
  [[nodiscard]] virtual std::int64_t realtime_ns() const noexcept = 0;
};

/// CLOCK_MONOTONIC: the clock of gpiod edge events and of the daemon.
class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  }
  [[nodiscard]] std::int64_t realtime_ns() const noexcept override {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  }
};

/// A clock that moves only when told to (tests, faster-than-real-time simulation).
class ManualClock final : public Clock {
 public:
  explicit ManualClock(std::int64_t start_ns = 0) : now_(start_ns) {}
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_; }
  /// The monotonic time plus an offset that only set_realtime_offset() changes (a step).
  [[nodiscard]] std::int64_t realtime_ns() const noexcept override {
    return now_ + realtime_offset_;
  }
  void set(std::int64_t t_ns) noexcept { now_ = t_ns; }
  void advance(std::int64_t dt_ns) noexcept { now_ += dt_ns; }
  void set_realtime_offset(std::int64_t offset_ns) noexcept { realtime_offset_ = offset_ns; }

 private:
  std::int64_t now_;
  std::int64_t realtime_offset_ = 1'700'000'000'000'000'000;  // late 2023
};

}  // namespace quatd::drivers
