// SPDX-License-Identifier: MIT
// Backend selection. Pseudo-terminals are recognised by their resolved path so that a symlink
// to /dev/pts/N (the usual way emulators publish a stable name) also goes to termios.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "quatd/drivers/serial/libserialport_port.hpp"
#include "quatd/drivers/serial/serial_port_options.hpp"
#include "quatd/drivers/serial/termios_port.hpp"

namespace quatd::drivers::serial {

Parity parse_parity(std::string_view s) {
  if (s == "none") return Parity::kNone;
  if (s == "odd") return Parity::kOdd;
  if (s == "even") return Parity::kEven;
  if (s == "mark") return Parity::kMark;
  if (s == "space") return Parity::kSpace;
  throw std::invalid_argument(fmt::format("'{}' (none, odd, even, mark, space)", s));
}

FlowControl parse_flow_control(std::string_view s) {
  if (s == "none") return FlowControl::kNone;
  if (s == "xonxoff") return FlowControl::kXonXoff;
  if (s == "rtscts") return FlowControl::kRtsCts;
  if (s == "dtrdsr") return FlowControl::kDtrDsr;
  throw std::invalid_argument(fmt::format("'{}' (none, xonxoff, rtscts, dtrdsr)", s));
}

PortBackend parse_backend(std::string_view s) {
  if (s == "auto") return PortBackend::kAuto;
  if (s == "termios") return PortBackend::kTermios;
  if (s == "libserialport") return PortBackend::kLibserialport;
  throw std::invalid_argument(fmt::format("'{}' (auto, termios, libserialport)", s));
}

std::string_view to_string(PortBackend b) noexcept {
  switch (b) {
    case PortBackend::kTermios:
      return "termios";
    case PortBackend::kLibserialport:
      return "libserialport";
    case PortBackend::kAuto:
      break;
  }
  return "auto";
}

bool is_pseudo_terminal(const std::string& path) {
  char resolved[PATH_MAX];
  if (!realpath(path.c_str(), resolved)) return false;
  const std::string_view r(resolved);
  return r.starts_with("/dev/pts/") || r == "/dev/ptmx";
}

std::unique_ptr<SerialPort> open_serial_port(const std::string& path,
                                             const SerialPortOptions& options) {
  switch (options.backend) {
    case PortBackend::kTermios:
      return TermiosPort::open(path, options);
    case PortBackend::kLibserialport:
      return LibserialportPort::open(path, options);
    case PortBackend::kAuto:
      break;
  }
  if (access(path.c_str(), F_OK) != 0) {
    throw std::system_error(errno, std::generic_category(),
                            fmt::format("serial port {}: cannot open", path));
  }
  if (is_pseudo_terminal(path)) return TermiosPort::open(path, options);
  try {
    return LibserialportPort::open(path, options);
  } catch (const std::system_error& e) {
    // Not a port libserialport knows (no /sys/class/tty entry): fall back to termios if the
    // file is a terminal at all; the termios open then reports its own precise error.
    if (e.code().value() != ENODEV) throw;
    const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    const bool tty = fd >= 0 && isatty(fd);
    if (fd >= 0) ::close(fd);
    if (!tty) throw;
    return TermiosPort::open(path, options);
  }
}

}  // namespace quatd::drivers::serial
