// SPDX-License-Identifier: MIT
// Source: anything that delivers Samples — a serial IMU, an I2C chip, a replayed log, a
// simulation. Sources are state machines with time passed in (docs/contributing.md §4): the loop
// calls step() when the source's fd is readable or its deadline has come, and never blocks in it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "quatd/drivers/sample.hpp"

namespace quatd::drivers {

/// One named fault or event counter, shown by `status` (e.g. "bad_frames", "reconnects").
struct Counter {
  std::string_view name;  ///< a string literal, snake_case
  std::uint64_t value = 0;
};

/// What the source is doing, for status and for the daemon's stale/watchdog logic.
enum class SourceState {
  kStarting,      ///< opening, probing, configuring
  kStreaming,     ///< samples flow
  kReconnecting,  ///< lost the device; retrying with backoff
  kEnded,         ///< a finite source (a replay without loop) has delivered everything
};
std::string_view to_string(SourceState s) noexcept;

class Source {
 public:
  virtual ~Source() = default;

  /// E.g. "serial:/dev/ttyUSB0 (witmotion, 115200 baud)".
  [[nodiscard]] virtual std::string describe() const = 0;

  /// A descriptor to wait on for readability, or -1 when only the deadline matters. It may
  /// change after a step (reconnect), so the caller asks again after every step.
  [[nodiscard]] virtual int poll_fd() const noexcept { return -1; }

  /// Does whatever is due at `now_ns` (monotonic), appends new samples to `out` in time order,
  /// and returns the monotonic time by which it must be called again (even if its fd stays
  /// quiet), or nullopt once the source has ended. Never blocks, never throws for device
  /// faults (they are counted and retried); throws only for configuration errors at start.
  virtual std::optional<std::int64_t> step(std::int64_t now_ns, std::vector<Sample>& out) = 0;

  [[nodiscard]] virtual SourceState state() const noexcept = 0;
  /// Why a source that has ended stopped early (a malformed log row, a read error), naming
  /// what failed; empty for a normal end. The daemon logs it and exits with status 1.
  [[nodiscard]] virtual std::string failure() const { return {}; }
  [[nodiscard]] virtual std::vector<Counter> counters() const = 0;
  /// True when the samples' times are on the host's monotonic clock (the `now_ns` of step());
  /// false when they keep a time line of their own (a replay with time=log), which has no
  /// wall-clock instant and no publication delay.
  [[nodiscard]] virtual bool host_time() const noexcept { return true; }
};

}  // namespace quatd::drivers
