// SPDX-License-Identifier: MIT
// make_source: the replay: and sim: schemes behind one call, for a composition root that
// dispatches a source URI by scheme.
#pragma once

#include <memory>

#include "quatd/drivers/clock.hpp"
#include "quatd/drivers/source.hpp"
#include "quatd/drivers/source_uri.hpp"

namespace quatd::sim {

/// make_replay_source for `replay:`, make_sim_source for `sim:`, nullptr for any other scheme
/// (not ours to judge). Throws what those throw (drivers::UriError naming the bad option, and
/// for a replay std::system_error / recording::FormatError when the log cannot be opened).
std::unique_ptr<drivers::Source> make_source(const drivers::SourceUri& uri,
                                             const drivers::Clock& clock);

}  // namespace quatd::sim
