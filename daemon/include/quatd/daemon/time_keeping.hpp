// SPDX-License-Identifier: MIT
// Time keeping for records: the offset from the host's monotonic clock (the samples' time
// line) to the wall clock, with its steps, and the distribution of the delay from a sample's
// measurement to its publication.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace quatd::daemon {

/// CLOCK_REALTIME − CLOCK_MONOTONIC, followed as the wall clock is slewed (NTP) and noticed
/// when it steps (settimeofday, a first NTP sync, a manual change).
class RealtimeOffset {
 public:
  /// A change of the offset larger than this between two readings is a step, ns (NTP slews
  /// at most 500 ppm: 0.5 ms a second).
  static constexpr std::int64_t kStepNs = 10'000'000;

  /// Takes one reading of both clocks; returns the step (new − old offset, ns) when the wall
  /// clock stepped since the previous reading.
  std::optional<std::int64_t> update(std::int64_t monotonic_ns, std::int64_t realtime_ns) noexcept;
  /// The offset of the latest reading; nullopt before the first.
  [[nodiscard]] std::optional<std::int64_t> offset_ns() const noexcept { return offset_; }
  [[nodiscard]] std::uint64_t steps() const noexcept { return steps_; }

 private:
  std::optional<std::int64_t> offset_;
  std::uint64_t steps_ = 0;
};

/// The latencies of the latest kCapacity samples (a ring), for status.
class LatencyWindow {
 public:
  static constexpr std::size_t kCapacity = 10'000;

  void add(std::int64_t latency_ns);

  struct Summary {
    std::size_t samples = 0;  ///< in the window
    std::int64_t p50_ns = 0;
    std::int64_t p99_ns = 0;
    std::int64_t max_ns = 0;
  };
  /// Nearest-rank percentiles over the window; all 0 when it is empty.
  [[nodiscard]] Summary summary() const;

 private:
  std::vector<std::int64_t> ring_;
  std::size_t next_ = 0;
};

}  // namespace quatd::daemon
