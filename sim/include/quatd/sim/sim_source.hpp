// SPDX-License-Identifier: MIT
// SimSource: generated samples as a live source, `sim:?motion=...`, paced like a replay.
#pragma once

#include <memory>
#include <string>

#include "quatd/drivers/clock.hpp"
#include "quatd/drivers/source_uri.hpp"
#include "quatd/sim/generator.hpp"
#include "quatd/sim/paced_source.hpp"

namespace quatd::sim {

/// A Generator behind PacedSource: real time by default (speed=1), time=host, endless unless
/// the config has a duration (then it ends, or restarts with loop=1). Counters: those of
/// PacedSource plus `dropped` (samples the sensor model lost).
class SimSource final : public PacedSource {
 public:
  SimSource(const SimConfig& config, const PacingOptions& options, const drivers::Clock& clock);
  [[nodiscard]] std::string describe() const override;
};

/// `sim:?motion=sine&rate=100&duration=60&seed=1&noise=default&mag=1` plus the pacing options
/// speed, loop, time and every key of sim_option_names() (docs/simulation.md). duration absent
/// means endless. Throws drivers::UriError naming the key for an unknown or bad option.
std::unique_ptr<SimSource> make_sim_source(const drivers::SourceUri& uri,
                                           const drivers::Clock& clock);

}  // namespace quatd::sim
