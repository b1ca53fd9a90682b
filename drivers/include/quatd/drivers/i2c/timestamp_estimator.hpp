// SPDX-License-Identifier: MIT
// TimestampEstimator: host monotonic times for samples that a chip produced on its own
// (inaccurate) oscillator, from observations "the newest of these n samples existed by t".
// Pure: no bus, no clock, no logging.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

namespace quatd::drivers::i2c {

/// How the estimator works (see docs/driver-sources.md §4, after the kernel's
/// inv_sensors_timestamp):
/// - the period is the least-squares slope of observation time over sample count across about
///   `window_ns` (points every 10 ms); a baseline whose end-to-end period is more than
///   `max_rate_error` from nominal is an outlier (lost samples, a stalled reader) and restarts;
/// - the sample times advance by that period; an observation earlier than the predicted time
///   of its newest sample pulls the prediction back at once (a sample cannot be read before it
///   exists), one later than predicted moves it forward by at most `max_slew` of the elapsed
///   time, so read latency and jitter (always late) are not inherited — unless the estimate
///   falls more than `max_lag_periods` behind the observation, which cannot be right;
/// - times are strictly increasing.
struct TimestampEstimatorParams {
  double nominal_period_ns = 1e6;  ///< the configured output period, ns
  double max_rate_error = 0.10;    ///< accepted |period/nominal − 1| (internal RC oscillators: %)
  std::int64_t window_ns = 2'000'000'000;      ///< period baseline, ns (default 2 s)
  std::int64_t min_baseline_ns = 100'000'000;  ///< shortest baseline used, ns (default 0.1 s)
  double max_slew = 0.0005;  ///< forward phase correction per elapsed time (default 0.05 %)
  /// The newest sample of an observation is at most this many periods older than it (a FIFO
  /// read returns everything up to the read; read latency adds a fraction). Default 1.5.
  double max_lag_periods = 1.5;
};

class TimestampEstimator {
 public:
  explicit TimestampEstimator(TimestampEstimatorParams params);

  /// `count` new samples whose newest existed by `observed_ns` (a data-ready edge: about then;
  /// a FIFO read: some time before). Appends their times, oldest first, to `out`.
  void observe(std::int64_t observed_ns, std::size_t count, std::vector<std::int64_t>& out);
  /// As above with a tighter bound on the observation's lateness, in periods (a data-ready
  /// edge comes within microseconds of its sample: 0.25 keeps a slow oscillator's estimate from
  /// trailing behind while the period converges).
  void observe(std::int64_t observed_ns, std::size_t count, std::vector<std::int64_t>& out,
               double max_lag_periods);

  /// Samples were lost (FIFO reset, re-initialisation): the next observation re-anchors the
  /// phase. The period estimate is kept (the oscillator has not changed).
  void restart() noexcept;

  /// The current period estimate, ns.
  [[nodiscard]] double period_ns() const noexcept { return period_ns_; }
  /// Baselines rejected as outliers.
  [[nodiscard]] std::uint64_t outliers() const noexcept { return outliers_; }

 private:
  struct Point {
    std::int64_t t_ns;
    std::uint64_t n;
  };
  void update_period(std::int64_t observed_ns);

  TimestampEstimatorParams p_;
  double period_ns_;
  bool anchored_ = false;
  double last_t_ns_ = 0.0;  ///< time given to the newest sample so far
  std::uint64_t n_ = 0;     ///< samples since the baseline started
  std::deque<Point> baseline_;
  std::uint64_t outliers_ = 0;
};

}  // namespace quatd::drivers::i2c
