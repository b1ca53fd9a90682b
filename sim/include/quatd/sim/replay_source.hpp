// SPDX-License-Identifier: MIT
// ReplaySource: a recorded log (docs/log-format.md) delivered as a live source, `replay:PATH?...`.
#pragma once

#include <memory>
#include <string>

#include "quatd/drivers/clock.hpp"
#include "quatd/drivers/source.hpp"
#include "quatd/drivers/source_uri.hpp"
#include "quatd/sim/paced_source.hpp"

namespace quatd::sim {

/// Streams the log row by row (constant memory) and paces it as PacedSource describes. The
/// header is read at construction: a missing file throws std::system_error, a bad header
/// (missing t/gyro/accel columns) recording::FormatError. A malformed row later ends the
/// replay with `bad_rows` = 1 and last_error() naming file, line and column.
class ReplaySource final : public PacedSource {
 public:
  ReplaySource(const std::string& path, const PacingOptions& options, const drivers::Clock& clock);
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

/// `replay:PATH?speed=1&loop=0&time=host` (options as in PacingOptions; `time` is `host` or
/// `log`). Throws drivers::UriError naming the key for an unknown or bad option, or for an
/// empty path; and what the ReplaySource constructor throws.
std::unique_ptr<ReplaySource> make_replay_source(const drivers::SourceUri& uri,
                                                 const drivers::Clock& clock);

}  // namespace quatd::sim
