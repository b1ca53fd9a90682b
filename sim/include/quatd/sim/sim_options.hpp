// SPDX-License-Identifier: MIT
// Named options of a simulation, as `sim:` URIs and `quatctl simulate --set KEY=VALUE` write
// them (docs/simulation.md lists every key with its unit and default).
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "quatd/sim/generator.hpp"

namespace quatd::sim {

/// Every key apply_sim_options() accepts.
const std::vector<std::string_view>& sim_option_names();

/// Applies `key=value` options to `config`. `noise` (none|default) is applied first whatever
/// its position, so that e.g. `noise=none&jitter_s=1e-4` keeps the jitter. Vector values are
/// comma separated ("0,0,1"). Throws std::invalid_argument "option KEY=VALUE: why" for an
/// unknown key or a bad value.
void apply_sim_options(SimConfig& config,
                       const std::vector<std::pair<std::string, std::string>>& options);

}  // namespace quatd::sim
