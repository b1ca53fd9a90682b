// SPDX-License-Identifier: MIT
// Running the quatctl binary from tests.
#pragma once

#include <string>
#include <vector>

#include "run_process.hpp"

namespace quatd::testing {

inline ProcessResult quatctl(std::vector<std::string> args, double timeout_s = 120.0) {
  args.insert(args.begin(), QUATCTL_PATH);
  return run_process(args, timeout_s);
}

inline const std::string kExcerpt = QUATD_SOURCE_DIR "/data/broad_21_fast_combined_30-60s.csv";

}  // namespace quatd::testing
