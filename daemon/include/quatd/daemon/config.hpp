// SPDX-License-Identifier: MIT
// Config: every option of the daemon (docs/configuration.md lists each key with its type,
// default and meaning). Read from a TOML file, then overridden by command-line flags.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "quatd/daemon/calibration.hpp"
#include "quatd/daemon/control_policy.hpp"
#include "quatd/daemon/frames.hpp"
#include "quatd/daemon/output_queue.hpp"
#include "quatd/daemon/redundancy.hpp"
#include "quatd/fusion/filter.hpp"

namespace quatd::daemon {

/// A bad configuration value; the message starts with the key, e.g.
/// "socket.mode: '0999' is not an octal file mode". Exit status 2.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bounds that a TOML key and its command-line flag share.
inline constexpr std::int64_t kMaxClientCount = 100000;  ///< every socket.*clients* count
/// daemon.coalesce_us's ceiling: a window longer than 20 ms would be felt as lag.
inline constexpr std::int64_t kMaxCoalesceUs = 20000;
inline constexpr double kMaxLineTimeoutS = 3600.0;  ///< socket.line_timeout_s

/// What to do with the gyro bias saved by the previous run ([state] bias_policy).
enum class BiasPolicy {
  kTrust,    ///< start from the saved bias (default)
  kRelearn,  ///< ignore it and learn again; the new estimate is still saved at stop
};

/// An external trigger line (trigger.lines): edges on `chip`'s line `offset`, called `name`
/// in TRIGGER records.
struct TriggerSpec {
  std::string name;
  std::string chip;
  unsigned offset = 0;
  friend bool operator==(const TriggerSpec&, const TriggerSpec&) = default;
};
/// Trigger lines at most (each one a descriptor and a kernel line request).
inline constexpr std::size_t kMaxTriggerLines = 16;

/// One IMU: a [[source]] table, the [source] table or a --source [NAME=]URI flag. Each has its
/// own driver, filter, validity, bias store and history (docs/drivers.md "Several IMUs").
struct SourceSpec {
  /// 1 to kMaxSourceNameBytes letters, digits, '_' or '-'; unnamed: "imu" + its position.
  std::string name;
  std::string uri;  ///< required
  /// source.mounting: sensor → body for this IMU, in place of calibration.mounting.
  std::optional<fusion::Quaternion> mounting;
  /// source.calibration_file: this IMU's `quatctl calibrate` file, in place of calibration.file.
  std::string calibration_file;
  /// source.state_file: this IMU's gyro bias file; "" = state.file (one source only) or none.
  std::string state_file;

  // Resolved by resolve_calibration_file(): what this IMU's pipeline applies.
  Calibration calibration;
  std::string calibration_quality;  ///< its file's [calibration.quality] as JSON; "" none
};
/// Sources at most (each an fd, a timer, a filter and a history).
inline constexpr std::size_t kMaxSources = 16;
inline constexpr std::size_t kMaxSourceNameBytes = 32;

struct Config {
  // [source] / [[source]]
  /// --source [NAME=]URI (repeatable), [source] uri or [[source]] tables; at least one.
  std::vector<SourceSpec> sources;
  /// [redundant] / --redundant: one output from several of the sources (docs/drivers.md
  /// "A redundant output"); its name is a source name clients watch.
  std::optional<RedundancySettings> redundant;

  // [socket]
  std::string socket_path = "/run/quatd/quatd.sock";  ///< socket.path / --socket
  mode_t socket_mode = 0660;                          ///< socket.mode / --socket-mode
  std::string socket_group;          ///< socket.group / --socket-group; "" keeps the daemon's group
  std::string listen;                ///< socket.listen / --listen, IPv4 "HOST:PORT"; "" = no TCP
  std::size_t max_clients = 64;      ///< socket.max_clients / --max-clients
  std::size_t max_tcp_clients = 16;  ///< socket.max_tcp_clients / --max-tcp-clients
  std::size_t reserved_local_clients = 4;  ///< socket.reserved_local_clients: never for TCP
  std::size_t max_clients_per_peer = 0;    ///< socket.max_clients_per_peer; 0: no limit
  double line_timeout_s = 10.0;            ///< socket.line_timeout_s / --line-timeout; 0: off

  // [output]
  QueueLimits queue;                            ///< output.queue_bytes, output.queue_records
  EarthFrame default_frame = EarthFrame::kEnu;  ///< output.frame / --frame
  BodyFrame default_body = BodyFrame::kFlu;     ///< output.body / --body
  /// output.declination_deg / --declination: magnetic declination, degrees east of true north
  /// ([-180, 180]); in 9D the heading then refers to true north. 0: magnetic north.
  double declination_deg = 0.0;
  double stale_after_s = 0.5;  ///< output.stale_after_s: no sample for this long → `stale`

  // [trigger]
  /// trigger.lines / --trigger NAME=CHIP:LINE: GPIO lines whose rising edges publish TRIGGER
  /// records (docs/protocol.md "Triggers"); read at start only.
  std::vector<TriggerSpec> triggers;

  // [filter]
  /// filter.tau_acc_s, tau_mag_s, use_mag, max_gap_s, init_duration_s, vehicle / --vehicle
  fusion::Params filter;

  // [calibration]
  Calibration calibration;
  /// calibration.file / --calibration: a file written by `quatctl calibrate` whose
  /// [calibration] keys are applied (resolve_calibration_file()); "" = none.
  std::string calibration_file;
  /// The [calibration.quality] table in force, as JSON text ("" = none); STATUS shows it.
  std::string calibration_quality;
  /// The [calibration] table itself gives sensor keys (gyro_bias, accel_*, mag_*): then a
  /// calibration file may not give them too.
  bool calibration_inline = false;

  // [control]
  ControlPolicy control;

  // [state]
  std::string state_file;  ///< state.file / --state-file; "" = do not persist the gyro bias
  BiasPolicy bias_policy = BiasPolicy::kTrust;  ///< state.bias_policy

  // [daemon]
  bool allow_root = false;       ///< daemon.allow_root / --allow-root
  unsigned wait_clients = 0;     ///< daemon.wait_clients / --wait-clients
  double drain_timeout_s = 5.0;  ///< daemon.drain_timeout_s / --drain-timeout
  /// daemon.coalesce_us / --coalesce-us: records wait at most this long to go out together
  /// (fewer sends per client); 0 = each wake-up's records at once.
  unsigned coalesce_us = 0;
  std::string log_level = "info";   ///< daemon.log_level / --log-level
  std::string log_target = "auto";  ///< daemon.log_target / --log-target: auto|stderr|journal
};

/// Parses TOML text; `origin` names it in messages. Unknown tables and keys are errors (a
/// typo must not be ignored). Does not require source.uri (a flag may give it).
Config parse_config(std::string_view toml_text, std::string_view origin);
/// Reads and parses a file; a missing or unreadable file is a ConfigError too.
Config load_config_file(const std::string& path);
/// Reads calibration_file (if any) into calibration and calibration_quality. Its [calibration]
/// keys are checked like the configuration's (a singular accelerometer matrix, a soft-iron
/// matrix that is not symmetric positive definite and non-finite values are errors naming the
/// file and key); a sensor key given in both places is an error. Throws ConfigError.
void resolve_calibration_file(Config& config);
/// Checks cross-key rules (a source given, names unique, queue limits not both 0, …).
void validate(const Config& config);

/// The gyro bias file of source `i`: its own state_file, else state.file for a lone source.
[[nodiscard]] std::string state_file_of(const Config& config, std::size_t i);
/// The calibration file in force for source `i` ("" none).
[[nodiscard]] std::string calibration_file_of(const Config& config, std::size_t i);

/// "NAME=URI" or a plain "URI" (then `name` stays empty): a NAME is what comes before the
/// first '=' when that holds none of ':', '?', '/' (a URI's scheme always has a ':'). A bad
/// NAME is a ConfigError naming `key` and the name.
SourceSpec parse_source_option(const std::string& text, std::string_view key);
/// Names the unnamed sources ("imu" + position) and checks the names: ConfigError naming `key`
/// and the name for an empty one, one with characters not allowed, or one given twice.
void name_sources(std::vector<SourceSpec>& sources, std::string_view key);
/// The error text for a name with characters not allowed, empty or too long; nullopt if good.
[[nodiscard]] std::optional<std::string> bad_source_name(std::string_view name);
/// `--redundant NAME=A,B[,...]`: the output's name and its members; ConfigError naming `key`.
[[nodiscard]] RedundancySettings parse_redundant_option(std::string_view text,
                                                        std::string_view key);

/// Parses "HOST:PORT" (IPv4 dotted quad, port 1–65535); a port alone ("2947" or ":2947")
/// means 127.0.0.1. Throws ConfigError naming `key`.
struct HostPort {
  std::string host;
  unsigned short port = 0;
};
HostPort parse_host_port(const std::string& text, std::string_view key);

std::string_view to_string(BiasPolicy p) noexcept;
/// "0660" → 0660; throws ConfigError naming `key` for anything else.
mode_t parse_octal_mode(const std::string& text, std::string_view key);
/// "trust" / "relearn"; throws ConfigError naming `key`.
BiasPolicy parse_bias_policy(const std::string& text, std::string_view key);
/// "ENU" / "NED" / "NWU"; throws ConfigError naming `key`.
EarthFrame parse_frame_option(const std::string& text, std::string_view key);
/// "NAME=CHIP:LINE" (NAME of letters, digits, '_' and '-'; CHIP a gpiochip name, path or
/// number; LINE its offset); ConfigError naming `key` and the text otherwise.
TriggerSpec parse_trigger_option(const std::string& text, std::string_view key);
/// At most kMaxTriggerLines, no name and no chip line twice; ConfigError naming `key`.
void check_triggers(const std::vector<TriggerSpec>& triggers, std::string_view key);
/// "FLU" or "FRD" (any letter case); ConfigError naming `key` otherwise.
BodyFrame parse_body_option(const std::string& text, std::string_view key);

}  // namespace quatd::daemon
