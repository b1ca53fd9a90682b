// SPDX-License-Identifier: MIT
// SerialPortOptions and open_serial_port(): line settings and the choice between
// libserialport (real ports) and a plain termios descriptor (pseudo-terminals, which
// libserialport 0.1.1 refuses: it looks the name up under /sys/class/tty and calls TIOCMGET).
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "quatd/drivers/serial_port.hpp"

namespace quatd::drivers::serial {

enum class Parity { kNone, kOdd, kEven, kMark, kSpace };
enum class FlowControl { kNone, kXonXoff, kRtsCts, kDtrDsr };
enum class PortBackend {
  kAuto,           ///< termios for pseudo-terminals, libserialport otherwise (see open_serial_port)
  kTermios,        ///< a plain termios file descriptor
  kLibserialport,  ///< libserialport 0.1.1
};

struct SerialPortOptions {
  int baud = 115200;  ///< bit/s (ignored by USB CDC-ACM devices and ptys)
  int data_bits = 8;  ///< 5..8
  Parity parity = Parity::kNone;
  int stop_bits = 1;  ///< 1 or 2
  FlowControl flow = FlowControl::kNone;
  PortBackend backend = PortBackend::kAuto;
};

/// Parsers for the textual option values ("none", "odd", …); nullopt-like failure is a throw of
/// std::invalid_argument naming the accepted values.
Parity parse_parity(std::string_view s);
FlowControl parse_flow_control(std::string_view s);
PortBackend parse_backend(std::string_view s);
std::string_view to_string(PortBackend b) noexcept;

/// True when `path` (after resolving symlinks) is a pseudo-terminal slave (/dev/pts/N).
bool is_pseudo_terminal(const std::string& path);

/// Opens and configures `path` non-blocking. With kAuto: a pseudo-terminal gets the termios
/// backend; anything else goes to libserialport, and when libserialport does not know the
/// device but the file is a terminal, the termios backend is used instead. Throws
/// std::system_error whose message names the path and the system error.
std::unique_ptr<SerialPort> open_serial_port(const std::string& path,
                                             const SerialPortOptions& options);

}  // namespace quatd::drivers::serial
