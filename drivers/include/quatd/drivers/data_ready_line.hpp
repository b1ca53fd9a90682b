// SPDX-License-Identifier: MIT
// DataReadyLine: a chip's data-ready interrupt pin, seen as timestamped rising edges.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "quatd/drivers/result.hpp"

namespace quatd::drivers {

class DataReadyLine {
 public:
  virtual ~DataReadyLine() = default;
  /// Readable when edge events are pending.
  [[nodiscard]] virtual int fd() const noexcept = 0;
  /// Appends the CLOCK_MONOTONIC times (ns) of the pending edges, without blocking; returns
  /// how many were appended.
  virtual Result<std::size_t> read_edges(std::vector<std::int64_t>& out) = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

}  // namespace quatd::drivers
