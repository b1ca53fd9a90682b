// SPDX-License-Identifier: MIT
// write_sim_log: a generated run as a log (docs/log-format.md) with truth columns.
#pragma once

#include <cstdint>
#include <string>

#include "quatd/sim/generator.hpp"

namespace quatd::sim {

/// Writes every remaining sample of `generator` (which must have a duration) to `path` ("-" =
/// stdout) with columns t,gx,gy,gz,ax,ay,az[,mx,my,mz],qw,qx,qy,qz. The comments are
/// `source=<source>` and the generator's metadata. Returns the number of rows. Throws
/// std::invalid_argument for an endless generator, std::system_error for write errors.
std::uint64_t write_sim_log(Generator& generator, const std::string& path,
                            const std::string& source);

}  // namespace quatd::sim
