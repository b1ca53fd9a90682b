// SPDX-License-Identifier: MIT
// Pacer: when each sample of a log is due on the monotonic clock during a replay at a given
// speed. Deadlines are absolute (start + log offset / speed), so sleeping until each one
// never accumulates drift, however long the replay runs.
#pragma once

#include <cmath>
#include <cstdint>

namespace quatd::quatctl {

class Pacer {
 public:
  /// `start_ns`: the monotonic time at which the log time `log_t0_ns` is due; `speed` > 0
  /// (2 = twice as fast as recorded).
  Pacer(std::int64_t start_ns, std::int64_t log_t0_ns, double speed) noexcept
      : start_ns_(start_ns), t0_ns_(log_t0_ns), speed_(speed) {}

  /// The monotonic deadline, ns, of the sample at log time `t_ns` (which may exceed the log's
  /// end when looping: pass the log time plus the loop offset).
  [[nodiscard]] std::int64_t due_ns(std::int64_t t_ns) const noexcept {
    return start_ns_ +
           static_cast<std::int64_t>(std::llround(static_cast<double>(t_ns - t0_ns_) / speed_));
  }

 private:
  std::int64_t start_ns_;
  std::int64_t t0_ns_;
  double speed_;
};

/// The log-time offset of the next pass when looping: the log's span plus one mean sample
/// period, so the first sample of the next pass follows the last one at the usual spacing.
/// `first_ns`/`last_ns`: log times of the first and last rows; `rows` ≥ 1.
constexpr std::int64_t loop_span_ns(std::int64_t first_ns, std::int64_t last_ns,
                                    std::int64_t rows) noexcept {
  const std::int64_t span = last_ns - first_ns;
  return rows > 1 ? span + span / (rows - 1) : 1'000'000;  // a single row repeats at 1 kHz
}

}  // namespace quatd::quatctl
