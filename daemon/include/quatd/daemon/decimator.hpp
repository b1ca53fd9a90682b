// SPDX-License-Identifier: MIT
// Decimator: lets through at most `rate_hz` records per second of sample time.
#pragma once

#include <cstdint>
#include <optional>

namespace quatd::daemon {

class Decimator {
 public:
  /// rate_hz 0 (default) lets every sample through.
  explicit Decimator(double rate_hz = 0.0) noexcept;

  /// True when the sample at `t_ns` (the sample's own time) is to be sent. Accepted samples
  /// follow a grid of period 1/rate_hz, so the long-run rate is the requested one even when it
  /// does not divide the input rate; a jump in time (gap, replay loop) restarts the grid.
  bool accept(std::int64_t t_ns) noexcept;

 private:
  std::int64_t period_ns_ = 0;
  std::optional<std::int64_t> next_ns_;
};

}  // namespace quatd::daemon
