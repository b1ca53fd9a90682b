// SPDX-License-Identifier: MIT
// Timestamp estimation as a lower envelope: observations are never earlier than the sample they
// report, so the estimate hugs their earliest values. The period is measured over a long
// baseline so read jitter divides by the baseline length (1 ms jitter over 2 s = 0.05 %).
#include "quatd/drivers/i2c/timestamp_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace quatd::drivers::i2c {
namespace {
// Baseline points are kept at most this often: enough resolution, bounded memory at 8 kHz.
constexpr std::int64_t kPointSpacingNs = 10'000'000;
}  // namespace

TimestampEstimator::TimestampEstimator(TimestampEstimatorParams params)
    : p_(params), period_ns_(params.nominal_period_ns) {}

void TimestampEstimator::restart() noexcept {
  anchored_ = false;
  baseline_.clear();
  n_ = 0;
}

void TimestampEstimator::update_period(std::int64_t observed_ns) {
  if (!baseline_.empty() && observed_ns - baseline_.back().t_ns < kPointSpacingNs) return;
  baseline_.push_back({observed_ns, n_});
  while (baseline_.size() > 2 && observed_ns - baseline_[1].t_ns >= p_.window_ns) {
    baseline_.pop_front();
  }
  const Point& old = baseline_.front();
  const std::int64_t span_ns = observed_ns - old.t_ns;
  if (span_ns < p_.min_baseline_ns || n_ <= old.n) return;
  // Lost samples or a stalled reader show as an end-to-end period far from nominal.
  const double end_to_end = static_cast<double>(span_ns) / static_cast<double>(n_ - old.n);
  if (std::abs(end_to_end / p_.nominal_period_ns - 1.0) > p_.max_rate_error) {
    ++outliers_;
    baseline_.clear();
    baseline_.push_back({observed_ns, n_});
    return;
  }
  // Least-squares slope of time over sample count: read jitter averages out over the window
  // (the end-to-end ratio keeps all of it at both ends).
  double mn = 0, mt = 0;
  for (const auto& q : baseline_) {
    mn += static_cast<double>(q.n - old.n);
    mt += static_cast<double>(q.t_ns - old.t_ns);
  }
  const double count = static_cast<double>(baseline_.size());
  mn /= count;
  mt /= count;
  double snn = 0, snt = 0;
  for (const auto& q : baseline_) {
    const double dn = static_cast<double>(q.n - old.n) - mn;
    snn += dn * dn;
    snt += dn * (static_cast<double>(q.t_ns - old.t_ns) - mt);
  }
  if (snn <= 0) return;
  const double measured = snt / snn;
  if (std::abs(measured / p_.nominal_period_ns - 1.0) > p_.max_rate_error) return;
  // Weight by the baseline length: a short early baseline moves the estimate a little, the full
  // window replaces it.
  const double w = std::min(1.0, static_cast<double>(span_ns) / static_cast<double>(p_.window_ns));
  period_ns_ += w * (measured - period_ns_);
}

void TimestampEstimator::observe(std::int64_t observed_ns, std::size_t count,
                                 std::vector<std::int64_t>& out) {
  observe(observed_ns, count, out, p_.max_lag_periods);
}

void TimestampEstimator::observe(std::int64_t observed_ns, std::size_t count,
                                 std::vector<std::int64_t>& out, double max_lag_periods) {
  if (count == 0) return;
  const double obs = static_cast<double>(observed_ns);
  if (!anchored_) {
    anchored_ = true;
    n_ = count;
    baseline_.clear();
    baseline_.push_back({observed_ns, n_});
    for (std::size_t i = 0; i < count; ++i) {
      out.push_back(static_cast<std::int64_t>(
          std::llround(obs - static_cast<double>(count - 1 - i) * period_ns_)));
    }
    last_t_ns_ = obs;
    return;
  }
  n_ += count;
  update_period(observed_ns);

  const double k = static_cast<double>(count);
  const double predicted = last_t_ns_ + k * period_ns_;
  const double e = obs - predicted;
  double newest = predicted;
  if (e < 0) {
    newest = obs;
  } else {
    newest += std::min(e, p_.max_slew * k * period_ns_);
  }
  // The newest sample of a read is at most max_lag_periods old (the FIFO holds everything up to
  // the read): an estimate older than that is wrong, not merely slow to catch up.
  newest = std::max(newest, obs - max_lag_periods * period_ns_);
  // Keep spacing positive even after a large pull-back.
  newest = std::max(newest, last_t_ns_ + 0.5 * k * period_ns_);
  const double step = (newest - last_t_ns_) / k;
  for (std::size_t i = 1; i <= count; ++i) {
    out.push_back(
        static_cast<std::int64_t>(std::llround(last_t_ns_ + step * static_cast<double>(i))));
  }
  last_t_ns_ = newest;
}

}  // namespace quatd::drivers::i2c
