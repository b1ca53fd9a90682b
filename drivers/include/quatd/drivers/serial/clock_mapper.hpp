// SPDX-License-Identifier: MIT
// ClockMapper: maps a device's sample clock onto the host monotonic clock from the times the
// samples arrived, so that samples do not inherit the jitter of serial/USB delivery.
//
// Every arrival gives one residual r = host − device. Transport delay only ever adds to it,
// so the smallest residuals are the truest: the mapped time is device + (the minimum of the
// residuals over a sliding window), the minimum taken after correcting each residual for the
// estimated drift (skew) between the two clocks. The skew is the least-squares slope through
// the minima of consecutive one-window blocks. A mapped time is never later than the
// arrival of its sample and never earlier than the previous mapped time.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>

namespace quatd::drivers::serial {

struct ClockMapperParams {
  std::int64_t window_ns = 500'000'000;  ///< sliding minimum window, device ns (default 0.5 s)
  std::size_t skew_blocks = 20;  ///< block minima in the skew fit (default 20 windows, 10 s)
  double max_skew = 0.05;        ///< |skew| limit, dimensionless (default 5 %)
};

class ClockMapper {
 public:
  explicit ClockMapper(ClockMapperParams p = {}) : p_(p) {}

  /// The host time of the sample taken at device time `dev_ns` that arrived at `host_ns`.
  /// A device clock that goes backwards restarts the mapping (counted in resets()).
  std::int64_t map(std::int64_t dev_ns, std::int64_t host_ns);
  /// Forgets everything (after a reconnect).
  void reset();

  /// Estimated host-vs-device rate error (host ns per device ns − 1), e.g. 1e-4 = 100 ppm.
  [[nodiscard]] double skew() const noexcept { return skew_; }
  [[nodiscard]] std::uint64_t resets() const noexcept { return resets_; }

 private:
  struct Point {
    std::int64_t dev_ns;
    double key;  // r − skew·dev: the residual referred to device time 0
  };
  struct Block {
    double dev_s;
    double r_ns;
  };
  void start_block(std::int64_t dev_ns);
  void fit_skew();

  ClockMapperParams p_;
  bool started_ = false;
  std::int64_t last_dev_ns_ = 0;
  std::int64_t last_out_ns_ = 0;
  double skew_ = 0.0;
  std::deque<Point> window_;  // increasing keys front to back (monotonic queue)
  std::deque<Block> blocks_;
  std::int64_t block_start_ns_ = 0;
  std::optional<Block> block_min_;
  std::uint64_t resets_ = 0;
};

}  // namespace quatd::drivers::serial
