// SPDX-License-Identifier: MIT
// SampleStream: samples in time order on a time line of their own (a log's times, a
// generator's times), pulled one at a time. PacedSource turns one into a drivers::Source.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "quatd/drivers/sample.hpp"
#include "quatd/drivers/source.hpp"

namespace quatd::sim {

class SampleStream {
 public:
  virtual ~SampleStream() = default;

  /// The next sample, its t_ns on the stream's own time line (non-decreasing), or nullopt at
  /// the end. Throws recording::FormatError for malformed data, std::system_error for I/O,
  /// recording::WouldBlock when the next sample has not arrived yet (a log on a FIFO): call
  /// again once poll_fd() is readable.
  virtual std::optional<drivers::Sample> next() = 0;
  /// The descriptor to wait on after a WouldBlock, or -1.
  [[nodiscard]] virtual int poll_fd() const noexcept { return -1; }
  /// Starts again at the first sample (for loop=1); the same samples come again.
  virtual void rewind() = 0;
  /// The nominal sample period, ns, when the stream knows it (a log's `rate_hz` metadata).
  [[nodiscard]] virtual std::optional<std::int64_t> period_ns() const = 0;
  /// E.g. "log.csv" or "motion sine, 100 Hz, seed 1".
  [[nodiscard]] virtual std::string describe() const = 0;
  /// Counters of the stream's own (e.g. the generator's dropped samples); none by default.
  virtual void append_counters(std::vector<drivers::Counter>& /*out*/) const {}
};

}  // namespace quatd::sim
