// SPDX-License-Identifier: MIT
// Each quatctl subcommand lives in its own file and registers itself on the app through one
// of these functions; main.cpp only lists them.
#pragma once

#include <numbers>
#include <stdexcept>

#include <CLI/CLI.hpp>

namespace quatd::quatctl {

/// A failure the user caused (bad file content, bad option value): exit status 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// quatctl watch lost its connection before quatd ended the stream: exit status
/// kExitConnectionLost, so that a script can tell a daemon that died from the end of a replay.
class WatchConnectionLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
inline constexpr int kExitConnectionLost = 3;

/// Degrees per radian, for what the commands print and write in degrees.
inline constexpr double kDeg = 180.0 / std::numbers::pi;

void add_fuse_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_plot_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_read_serial_command(CLI::App& app);
void add_serve_pty_command(CLI::App& app);
void add_record_command(CLI::App& app);
/// `get` and `status`.
void add_query_commands(CLI::App& app);
void add_watch_command(CLI::App& app);
void add_allan_command(CLI::App& app);
void add_calibrate_command(CLI::App& app);

}  // namespace quatd::quatctl
