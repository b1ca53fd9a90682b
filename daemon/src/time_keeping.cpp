// SPDX-License-Identifier: MIT
#include "quatd/daemon/time_keeping.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace quatd::daemon {

std::optional<std::int64_t> RealtimeOffset::update(std::int64_t monotonic_ns,
                                                   std::int64_t realtime_ns) noexcept {
  const std::int64_t now = realtime_ns - monotonic_ns;
  std::optional<std::int64_t> step;
  if (offset_ && std::llabs(now - *offset_) > kStepNs) {
    step = now - *offset_;
    ++steps_;
  }
  offset_ = now;
  return step;
}

void LatencyWindow::add(std::int64_t latency_ns) {
  if (ring_.size() < kCapacity) {
    ring_.push_back(latency_ns);
    return;
  }
  ring_[next_] = latency_ns;
  next_ = (next_ + 1) % kCapacity;
}

LatencyWindow::Summary LatencyWindow::summary() const {
  Summary s;
  s.samples = ring_.size();
  if (ring_.empty()) return s;
  std::vector<std::int64_t> v = ring_;
  std::sort(v.begin(), v.end());
  // Nearest rank: the smallest value with at least p of the samples at or below it.
  const auto rank = [&v](double p) {
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
    return v[std::clamp<std::size_t>(k, 1, v.size()) - 1];
  };
  s.p50_ns = rank(0.50);
  s.p99_ns = rank(0.99);
  s.max_ns = v.back();
  return s;
}

}  // namespace quatd::daemon
