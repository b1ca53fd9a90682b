// SPDX-License-Identifier: MIT
// How quatctl's client subcommands (watch, get, status, record) reach a running quatd: the
// shared --socket / --tcp options, connecting with errors that say what to check, and the
// readable printing of records.
#pragma once

#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "quatd/client/connection.hpp"
#include "quatd/client/record.hpp"

namespace quatd::quatctl {

inline constexpr const char* kDefaultSocket = "/run/quatd/quatd.sock";
/// How long one answer from the daemon may take (ms).
inline constexpr int kAnswerTimeoutMs = 5000;

struct DaemonAddress {
  std::string socket = kDefaultSocket;  ///< Unix socket path
  std::string tcp;                      ///< "HOST:PORT" (IPv4); used instead of socket when set
  std::string source;                   ///< --source NAME: which IMU of the daemon; "" its first
};

/// Adds --socket PATH and --tcp HOST:PORT (mutually exclusive) and --source NAME to `cmd`.
void add_address_options(CLI::App& cmd, DaemonAddress& address);
/// A watch command's JSON text with the address's source added (when one was chosen).
std::string watch_text(nlohmann::json watch, const DaemonAddress& address);

/// Connects and checks the greeting. Throws std::runtime_error naming the address, the
/// reason and what to check ("is quatd running?", permissions).
/// The greeting line goes to `*greeting` when it is given.
client::Connection connect_to_daemon(const DaemonAddress& address, std::string* greeting = nullptr);

/// How a record is printed for people.
struct PrintOptions {
  bool degrees = false;      ///< euler angles in degrees, gyro in deg/s
  std::uint32_t extras = 0;  ///< client::Extra columns after the payload
};

/// The column header line matching print_record() for `format`.
std::string record_header(client::FrameFormat format, const PrintOptions& options);
/// One record as aligned columns: seq, t, the payload, the flags ("-" when none).
std::string record_line(const client::Record& record, const PrintOptions& options);

/// Reads the value of --format (quaternion|matrix|euler|raw), a UsageError otherwise.
client::FrameFormat format_option(const std::string& name);
/// Reads the value of --frame (ENU|NED|NWU, any case), upper-cased; a UsageError otherwise.
std::string frame_option(const std::string& name);
/// "FLU" or "FRD" from any letter case; UsageError naming --body otherwise.
std::string body_option(const std::string& name);
/// Reads the value of --extras (names separated by commas, docs/protocol.md "Extras") as
/// client::Extra bits; a UsageError naming an unknown one.
std::uint32_t extras_option(const std::string& names);

}  // namespace quatd::quatctl
