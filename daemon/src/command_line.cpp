// SPDX-License-Identifier: MIT
#include "quatd/daemon/command_line.hpp"

#include <fmt/format.h>

namespace quatd::daemon {
namespace {

/// The flag's value when within [min, max] (the bounds of its TOML key), else ConfigError.
std::size_t count_in_range(const char* flag, std::size_t v, std::int64_t min, std::int64_t max) {
  if (static_cast<std::int64_t>(v) < min || v > static_cast<std::size_t>(max))
    throw ConfigError(fmt::format("{}: {} is out of range [{}, {}]", flag, v, min, max));
  return v;
}

}  // namespace

void CommandLine::add_to(CLI::App& app) {
  app.add_option(
      "--source", sources,
      "[NAME=]URI, repeatable (one per IMU; unnamed: imu0, imu1, ...): replay:PATH?speed=1, "
      "serial:, i2c:, spi:, iio:, sim:");
  app.add_option("--redundant", redundant,
                 "NAME=SOURCE,SOURCE[,...]: one cross-checked output from these sources, watched "
                 "as source NAME (redundant.*)");
  app.add_option("-c,--config", config_path, "TOML configuration file");
  app.add_option("--socket", socket, "Unix socket path (default /run/quatd/quatd.sock)");
  app.add_option("--socket-mode", socket_mode, "Unix socket file mode, octal (default 0660)");
  app.add_option("--socket-group", socket_group, "group owning the Unix socket");
  app.add_option("--listen", listen, "also listen on TCP IPv4 HOST:PORT (default off)");
  app.add_option("--max-clients", max_clients, "connections accepted at once (default 64)");
  app.add_option("--max-tcp-clients", max_tcp_clients, "of which TCP at most (default 16)");
  app.add_option("--reserved-local-clients", reserved_local_clients,
                 "of --max-clients, slots never given to TCP (default 4)");
  app.add_option("--max-clients-per-peer", max_clients_per_peer,
                 "connections per TCP address or Unix uid (default 0: no limit)");
  app.add_option("--line-timeout", line_timeout_s,
                 "seconds a connection may go without completing a command line (default 10; 0 "
                 "off)");
  app.add_option("--frame", frame, "default output earth frame: ENU, NED or NWU");
  app.add_option("--body", body, "default body axes convention: FLU or FRD");
  app.add_option("--declination", declination_deg,
                 "magnetic declination, degrees east of true north: 9D heading from true north");
  app.add_option("--queue-bytes", queue_bytes, "per-client output queue limit in bytes");
  app.add_option("--queue-records", queue_records, "per-client output queue limit in records");
  app.add_option("--calibration", calibration,
                 "calibration file from quatctl calibrate (calibration.file)");
  app.add_option("--state-file", state_file, "file that keeps the gyro bias across restarts");
  app.add_option("--bias-policy", bias_policy, "saved gyro bias: trust or relearn");
  app.add_option("--wait-clients", wait_clients,
                 "start the source only once N clients have sent a watch command");
  app.add_option("--drain-timeout", drain_timeout_s,
                 "seconds to wait for client queues to flush before exiting (default 5)");
  app.add_option("--coalesce-us", coalesce_us,
                 "let records wait up to this many µs to go out to each client together (0 = "
                 "off, the default; at most 20000)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off");
  app.add_option("--log-target", log_target, "auto, stderr or journal");
  app.add_flag("--allow-root", allow_root, "run even as root (not recommended)");
  app.add_option("--trigger", triggers,
                 "NAME=CHIP:LINE: a GPIO line whose rising edges publish TRIGGER records "
                 "(repeatable)");
  app.add_flag("--vehicle", vehicle,
               "vehicle mode: hold turns and braking out of the tilt estimate (filter.vehicle)");
}

void CommandLine::apply(Config& c) const {
  if (!sources.empty()) {
    std::vector<SourceSpec> given;
    for (const auto& text : sources)
      given.push_back(parse_source_option(text, "--source"));
    name_sources(given, "--source");
    // The file's other keys for a source of the same name (its mounting, files) stay.
    for (auto& g : given)
      for (const auto& f : c.sources)
        if (f.name == g.name) {
          const std::string uri = g.uri;
          g = f;
          g.uri = uri;
        }
    c.sources = std::move(given);
  }
  if (redundant) {
    RedundancySettings r = parse_redundant_option(*redundant, "--redundant");
    if (c.redundant) {  // the file's bounds stay
      c.redundant->name = std::move(r.name);
      c.redundant->members = std::move(r.members);
    } else {
      c.redundant = std::move(r);
    }
  }
  if (socket) c.socket_path = *socket;
  if (socket_mode) c.socket_mode = parse_octal_mode(*socket_mode, "--socket-mode");
  if (socket_group) c.socket_group = *socket_group;
  if (listen) c.listen = *listen;
  if (max_clients)
    c.max_clients = count_in_range("--max-clients", *max_clients, 1, kMaxClientCount);
  if (max_tcp_clients)
    c.max_tcp_clients = count_in_range("--max-tcp-clients", *max_tcp_clients, 0, kMaxClientCount);
  if (reserved_local_clients)
    c.reserved_local_clients =
        count_in_range("--reserved-local-clients", *reserved_local_clients, 0, kMaxClientCount);
  if (max_clients_per_peer)
    c.max_clients_per_peer =
        count_in_range("--max-clients-per-peer", *max_clients_per_peer, 0, kMaxClientCount);
  if (line_timeout_s) {
    if (!(*line_timeout_s >= 0.0 && *line_timeout_s <= kMaxLineTimeoutS))
      throw ConfigError(fmt::format("--line-timeout: {} is out of range [0, {}] s", *line_timeout_s,
                                    kMaxLineTimeoutS));
    c.line_timeout_s = *line_timeout_s;
  }
  if (frame) c.default_frame = parse_frame_option(*frame, "--frame");
  if (body) c.default_body = parse_body_option(*body, "--body");
  if (declination_deg) {
    if (!(*declination_deg >= -180.0 && *declination_deg <= 180.0))
      throw ConfigError(
          fmt::format("--declination: {} is out of range [-180, 180] degrees", *declination_deg));
    c.declination_deg = *declination_deg;
  }
  if (queue_bytes) c.queue.max_bytes = *queue_bytes;
  if (queue_records) c.queue.max_records = *queue_records;
  if (state_file) c.state_file = *state_file;
  if (calibration) {
    if (calibration->empty()) throw ConfigError("--calibration: must not be empty");
    c.calibration_file = *calibration;
  }
  if (bias_policy) c.bias_policy = parse_bias_policy(*bias_policy, "--bias-policy");
  if (wait_clients) c.wait_clients = *wait_clients;
  if (drain_timeout_s) {
    if (!(*drain_timeout_s >= 0.0 && *drain_timeout_s <= 3600.0))
      throw ConfigError("--drain-timeout: must be in [0, 3600] s");
    c.drain_timeout_s = *drain_timeout_s;
  }
  if (coalesce_us)
    c.coalesce_us =
        static_cast<unsigned>(count_in_range("--coalesce-us", *coalesce_us, 0, kMaxCoalesceUs));
  if (log_level) c.log_level = *log_level;
  if (log_target) c.log_target = *log_target;
  if (allow_root) c.allow_root = true;
  if (vehicle) c.filter.vehicle = true;
  if (!triggers.empty()) {
    c.triggers.clear();
    for (const auto& t : triggers)
      c.triggers.push_back(parse_trigger_option(t, "--trigger"));
    check_triggers(c.triggers, "--trigger");
  }
}

Config CommandLine::build() const {
  Config c = config_path.empty() ? Config{} : load_config_file(config_path);
  apply(c);
  resolve_calibration_file(c);
  validate(c);
  return c;
}

}  // namespace quatd::daemon
