// SPDX-License-Identifier: MIT
#include "quatd/sim/sources.hpp"

#include "quatd/sim/replay_source.hpp"
#include "quatd/sim/sim_source.hpp"

namespace quatd::sim {

std::unique_ptr<drivers::Source> make_source(const drivers::SourceUri& uri,
                                             const drivers::Clock& clock) {
  if (uri.scheme == "replay") return make_replay_source(uri, clock);
  if (uri.scheme == "sim") return make_sim_source(uri, clock);
  return nullptr;
}

}  // namespace quatd::sim
