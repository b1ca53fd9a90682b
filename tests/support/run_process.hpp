// SPDX-License-Identifier: MIT
// Runs a program to completion with a time limit, capturing its exit status and output, for
// tests of the command-line tools.
#pragma once

#include <string>
#include <vector>

namespace quatd::testing {

struct ProcessResult {
  int exit_code = -1;      ///< the exit status, or 128 + signal; -1 if it had to be killed
  bool timed_out = false;  ///< killed after the time limit
  std::string out;         ///< standard output
  std::string err;         ///< standard error
};

/// Runs argv[0] (a path) with the arguments, no standard input, and waits at most
/// `timeout_s` seconds before killing it.
ProcessResult run_process(const std::vector<std::string>& argv, double timeout_s = 60.0);

}  // namespace quatd::testing
