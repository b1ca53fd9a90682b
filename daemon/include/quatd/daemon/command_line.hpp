// SPDX-License-Identifier: MIT
// The daemon's command line (CLI11): `quatd --source [NAME=]URI… [--config FILE] [--socket PATH]
// [--listen HOST:PORT] …`. Flags override the config file's keys, also after a SIGHUP reload.
#pragma once

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "quatd/daemon/config.hpp"

namespace quatd::daemon {

/// What was given on the command line; unset options leave the config file's value.
struct CommandLine {
  std::string config_path;  ///< --config FILE; "" = defaults only
  /// --source [NAME=]URI, repeatable: replace the file's sources (a file's source of the same
  /// name lends its other keys).
  std::vector<std::string> sources;
  std::optional<std::string> socket, socket_mode, socket_group, listen, frame, body, state_file,
      calibration, bias_policy, log_level, log_target;
  std::optional<std::size_t> max_clients, max_tcp_clients, reserved_local_clients,
      max_clients_per_peer, queue_bytes, queue_records, coalesce_us;
  std::optional<unsigned> wait_clients;
  std::optional<std::string> redundant;  ///< --redundant NAME=A,B: replaces [redundant]'s members
  std::vector<std::string> triggers;     ///< --trigger, repeatable; replace trigger.lines
  std::optional<double> drain_timeout_s, line_timeout_s, declination_deg;
  bool allow_root = false;
  bool vehicle = false;

  /// Registers every flag on `app`.
  void add_to(CLI::App& app);
  /// Writes the given flags into `config`; throws ConfigError naming the flag.
  void apply(Config& config) const;
  /// The config file (if any), then the flags, then the calibration file, then validate():
  /// the daemon's configuration.
  [[nodiscard]] Config build() const;
};

}  // namespace quatd::daemon
