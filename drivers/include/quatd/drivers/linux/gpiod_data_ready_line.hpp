// SPDX-License-Identifier: MIT
// GpiodDataReadyLine: a chip's data-ready pin through libgpiod 1.6 (GPIO uAPI v1), requested
// for rising-edge events. Edge times come from the kernel: CLOCK_MONOTONIC on Linux >= 5.7
// (CLOCK_REALTIME before, which this class cannot correct; docs/driver-sources.md §3.2).
#pragma once

#include <memory>
#include <string>

#include "quatd/drivers/data_ready_line.hpp"

namespace quatd::drivers::linux_io {

class GpiodDataReadyLine final : public DataReadyLine {
 public:
  /// `chip`: a gpiochip name, path, label or number (libgpiod's lookup). Throws
  /// std::system_error naming the chip and line when the chip cannot be opened, the offset does
  /// not exist or the line is busy. The kernel buffers 16 edges per line: read them at least
  /// every 16 samples or some are lost (the source then falls back to the read time).
  GpiodDataReadyLine(const std::string& chip, unsigned offset);
  ~GpiodDataReadyLine() override;

  [[nodiscard]] int fd() const noexcept override;
  /// Reads all pending edge events without blocking; times in ns.
  Result<std::size_t> read_edges(std::vector<std::int64_t>& out) override;
  [[nodiscard]] std::string describe() const override { return description_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string description_;
};

}  // namespace quatd::drivers::linux_io
