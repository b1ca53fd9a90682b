// SPDX-License-Identifier: MIT
// Which log a benchmark reads: $QUATD_BENCH_LOG (e.g. a whole BROAD trial), else the excerpt
// bundled in data/.
#pragma once

#include <cstdlib>
#include <string>

namespace quatd::bench {

inline std::string bench_log_path() {
  if (const char* p = std::getenv("QUATD_BENCH_LOG"); p && *p) return p;
  return QUATD_SOURCE_DIR "/data/broad_21_fast_combined_30-60s.csv";
}

}  // namespace quatd::bench
