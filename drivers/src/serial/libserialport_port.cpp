// SPDX-License-Identifier: MIT
// LibserialportPort: libserialport does the line configuration (including DTR/DSR flow
// control and non-standard baud rates that termios constants cannot express); reads go
// straight to its descriptor through the termios port's read, on VMIN=1: libserialport leaves
// VMIN=0, where sp_nonblocking_read reads 0 bytes both on a quiet line and after an unplug
// (docs/driver-sources.md §3.4), so telling them apart would cost a poll(2) per read.
#include "quatd/drivers/serial/libserialport_port.hpp"

#include <libserialport.h>

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <system_error>

#include <fmt/format.h>

#include "quatd/drivers/serial/termios_port.hpp"

namespace quatd::drivers::serial {
namespace {

std::string last_message() {
  char* m = sp_last_error_message();
  std::string s = m ? m : "unknown error";
  sp_free_error_message(m);
  return s;
}

// Turns a failed sp_* call into a system_error naming the path and libserialport's message.
void check(sp_return r, const std::string& path, const char* what) {
  if (r >= SP_OK) return;
  int err = EINVAL;
  std::string msg;
  switch (r) {
    case SP_ERR_FAIL:
      err = sp_last_error_code();
      msg = last_message();
      break;
    case SP_ERR_MEM:
      err = ENOMEM;
      msg = "out of memory";
      break;
    case SP_ERR_SUPP:
      err = ENOTSUP;
      msg = "not supported by this device";
      break;
    default:
      msg = "invalid argument";
      break;
  }
  throw std::system_error(err, std::generic_category(),
                          fmt::format("serial port {}: {} ({})", path, what, msg));
}

sp_parity to_sp(Parity p) {
  switch (p) {
    case Parity::kOdd:
      return SP_PARITY_ODD;
    case Parity::kEven:
      return SP_PARITY_EVEN;
    case Parity::kMark:
      return SP_PARITY_MARK;
    case Parity::kSpace:
      return SP_PARITY_SPACE;
    case Parity::kNone:
      break;
  }
  return SP_PARITY_NONE;
}

sp_flowcontrol to_sp(FlowControl f) {
  switch (f) {
    case FlowControl::kXonXoff:
      return SP_FLOWCONTROL_XONXOFF;
    case FlowControl::kRtsCts:
      return SP_FLOWCONTROL_RTSCTS;
    case FlowControl::kDtrDsr:
      return SP_FLOWCONTROL_DTRDSR;
    case FlowControl::kNone:
      break;
  }
  return SP_FLOWCONTROL_NONE;
}

}  // namespace

std::unique_ptr<LibserialportPort> LibserialportPort::open(const std::string& path,
                                                           const SerialPortOptions& o) {
  // libserialport finds a port by the name after "/dev/" under /sys/class/tty, so a udev
  // symlink (/dev/serial/by-id/…) must be resolved to the device node first.
  char resolved[PATH_MAX];
  const std::string node = realpath(path.c_str(), resolved) ? std::string(resolved) : path;
  sp_port* port = nullptr;
  if (sp_get_port_by_name(node.c_str(), &port) != SP_OK) {
    // libserialport finds ports through /sys/class/tty; a pty or a plain file is unknown.
    throw std::system_error(ENODEV, std::generic_category(),
                            fmt::format("serial port {}: not known to libserialport", path));
  }
  if (const auto r = sp_open(port, SP_MODE_READ_WRITE); r != SP_OK) {
    try {
      check(r, path, "cannot open");
    } catch (...) {
      sp_free_port(port);
      throw;
    }
  }
  int fd = -1;
  try {
    check(sp_set_baudrate(port, o.baud), path, "cannot set baud rate");
    check(sp_set_bits(port, o.data_bits), path, "cannot set data bits");
    check(sp_set_parity(port, to_sp(o.parity)), path, "cannot set parity");
    check(sp_set_stopbits(port, o.stop_bits), path, "cannot set stop bits");
    check(sp_set_flowcontrol(port, to_sp(o.flow)), path, "cannot set flow control");
    check(sp_get_port_handle(port, &fd), path, "no descriptor");
    set_read_semantics(fd, path);
  } catch (...) {
    sp_close(port);
    sp_free_port(port);
    throw;
  }
  return std::unique_ptr<LibserialportPort>(new LibserialportPort(port, fd, path));
}

LibserialportPort::~LibserialportPort() {
  sp_close(port_);
  sp_free_port(port_);
}

Result<std::size_t> LibserialportPort::read(std::span<std::uint8_t> buf) {
  return read_nonblocking(fd_, buf);
}

Result<std::size_t> LibserialportPort::write(std::span<const std::uint8_t> data) {
  const sp_return n = sp_nonblocking_write(port_, data.data(), data.size());
  if (n >= 0) return static_cast<std::size_t>(n);
  if (n == SP_ERR_FAIL) {
    return tl::unexpected(std::error_code(sp_last_error_code(), std::generic_category()));
  }
  return error(std::errc::io_error);
}

}  // namespace quatd::drivers::serial
