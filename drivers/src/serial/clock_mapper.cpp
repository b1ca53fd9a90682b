// SPDX-License-Identifier: MIT
// ClockMapper (see the header for the method). The sliding minimum is a monotonic queue, so a
// sample costs O(1) amortised even at kHz rates; the skew changes once per window, when the
// queue's keys are recomputed.
#include "quatd/drivers/serial/clock_mapper.hpp"

#include <algorithm>
#include <cmath>

namespace quatd::drivers::serial {

void ClockMapper::reset() {
  started_ = false;
  skew_ = 0.0;
  window_.clear();
  blocks_.clear();
  block_min_.reset();
}

std::int64_t ClockMapper::map(std::int64_t dev_ns, std::int64_t host_ns) {
  if (started_ && dev_ns < last_dev_ns_) {
    ++resets_;
    const std::int64_t keep = last_out_ns_;
    reset();
    last_out_ns_ = keep;
    started_ = false;
  }
  const double r = static_cast<double>(host_ns - dev_ns);
  const double dev = static_cast<double>(dev_ns);
  if (!started_) {
    started_ = true;
    start_block(dev_ns);
  }
  last_dev_ns_ = dev_ns;

  if (dev_ns - block_start_ns_ >= p_.window_ns) {
    if (block_min_) blocks_.push_back(*block_min_);
    while (blocks_.size() > p_.skew_blocks)
      blocks_.pop_front();
    fit_skew();
    start_block(dev_ns);
  }
  if (!block_min_ || r < block_min_->r_ns) block_min_ = Block{dev * 1e-9, r};

  const double key = r - skew_ * dev;
  while (!window_.empty() && window_.back().key >= key)
    window_.pop_back();
  window_.push_back({dev_ns, key});
  while (window_.front().dev_ns < dev_ns - p_.window_ns)
    window_.pop_front();

  const double offset = window_.front().key + skew_ * dev;
  auto out = dev_ns + static_cast<std::int64_t>(std::floor(offset));
  out = std::min(out, host_ns);
  if (out <= last_out_ns_) out = last_out_ns_ + 1;
  last_out_ns_ = out;
  return out;
}

void ClockMapper::start_block(std::int64_t dev_ns) {
  block_start_ns_ = dev_ns;
  block_min_.reset();
}

void ClockMapper::fit_skew() {
  if (blocks_.size() < 2) return;
  double mx = 0, my = 0;
  for (const auto& b : blocks_) {
    mx += b.dev_s;
    my += b.r_ns;
  }
  const auto n = static_cast<double>(blocks_.size());
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0;
  for (const auto& b : blocks_) {
    sxx += (b.dev_s - mx) * (b.dev_s - mx);
    sxy += (b.dev_s - mx) * (b.r_ns - my);
  }
  if (sxx <= 0) return;
  const double s = std::clamp(sxy / sxx * 1e-9, -p_.max_skew, p_.max_skew);
  if (s == skew_) return;
  // Re-reference the stored keys to the new skew: key = r − skew·dev.
  std::deque<Point> rebuilt;
  for (const auto& pt : window_) {
    const double k = pt.key + (skew_ - s) * static_cast<double>(pt.dev_ns);
    while (!rebuilt.empty() && rebuilt.back().key >= k)
      rebuilt.pop_back();
    rebuilt.push_back({pt.dev_ns, k});
  }
  window_ = std::move(rebuilt);
  skew_ = s;
}

}  // namespace quatd::drivers::serial
