// SPDX-License-Identifier: MIT
// TermiosPort: raw termios on a non-blocking descriptor. This is the path for pseudo-terminals
// (emulated devices, tests); it also works for real ttys with standard baud rates. A pty slave
// whose master has closed reads EIO; a USB serial device that went away (a hung-up terminal)
// reads end-of-file. VMIN=1 is what lets one read(2) tell those from a quiet line without a
// poll(2) first: with VMIN=0 a quiet line also reads 0 bytes, with VMIN=1 it fails EAGAIN
// (n_tty_read in the Linux kernel; the descriptor is non-blocking, so VMIN never blocks).
#include "quatd/drivers/serial/termios_port.hpp"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <system_error>
#include <utility>

#include <fmt/format.h>

namespace quatd::drivers::serial {
namespace {

[[noreturn]] void fail(int err, const std::string& path, const std::string& what) {
  throw std::system_error(err, std::generic_category(),
                          fmt::format("serial port {}: {}", path, what));
}

speed_t to_speed(int baud, const std::string& path) {
  constexpr std::array<std::pair<int, speed_t>, 20> kSpeeds{{
      {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},
      {19200, B19200},     {38400, B38400},     {57600, B57600},     {115200, B115200},
      {230400, B230400},   {460800, B460800},   {500000, B500000},   {576000, B576000},
      {921600, B921600},   {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000},
      {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000}, {4000000, B4000000},
  }};
  for (const auto& [b, s] : kSpeeds) {
    if (b == baud) return s;
  }
  fail(EINVAL, path,
       fmt::format("baud {} is not a standard termios speed (use backend=libserialport)", baud));
}

void configure(int fd, const std::string& path, const SerialPortOptions& o) {
  termios t{};
  if (tcgetattr(fd, &t) != 0) fail(errno, path, "not a terminal (tcgetattr)");
  cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE);
  switch (o.data_bits) {
    case 5:
      t.c_cflag |= CS5;
      break;
    case 6:
      t.c_cflag |= CS6;
      break;
    case 7:
      t.c_cflag |= CS7;
      break;
    case 8:
      t.c_cflag |= CS8;
      break;
    default:
      fail(EINVAL, path, fmt::format("data bits {} (5..8)", o.data_bits));
  }
  t.c_cflag &= ~static_cast<tcflag_t>(PARENB | PARODD | CMSPAR);
  switch (o.parity) {
    case Parity::kNone:
      break;
    case Parity::kOdd:
      t.c_cflag |= PARENB | PARODD;
      break;
    case Parity::kEven:
      t.c_cflag |= PARENB;
      break;
    case Parity::kMark:
      t.c_cflag |= PARENB | PARODD | CMSPAR;
      break;
    case Parity::kSpace:
      t.c_cflag |= PARENB | CMSPAR;
      break;
  }
  if (o.stop_bits == 2) {
    t.c_cflag |= CSTOPB;
  } else {
    t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB);
  }
  t.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS);
  t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  switch (o.flow) {
    case FlowControl::kNone:
      break;
    case FlowControl::kXonXoff:
      t.c_iflag |= IXON | IXOFF;
      break;
    case FlowControl::kRtsCts:
      t.c_cflag |= CRTSCTS;
      break;
    case FlowControl::kDtrDsr:
      fail(EINVAL, path, "DTR/DSR flow control needs backend=libserialport");
  }
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  const speed_t speed = to_speed(o.baud, path);
  cfsetispeed(&t, speed);
  cfsetospeed(&t, speed);
  if (tcsetattr(fd, TCSANOW, &t) != 0) fail(errno, path, "cannot configure (tcsetattr)");
}

}  // namespace

void set_read_semantics(int fd, const std::string& path) {
  termios t{};
  if (tcgetattr(fd, &t) != 0) fail(errno, path, "not a terminal (tcgetattr)");
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  if (tcsetattr(fd, TCSANOW, &t) != 0) fail(errno, path, "cannot configure (tcsetattr)");
  const int fl = fcntl(fd, F_GETFL);
  if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) != 0) fail(errno, path, "fcntl");
}

Result<std::size_t> read_nonblocking(int fd, std::span<std::uint8_t> buf) {
  const ssize_t n = ::read(fd, buf.data(), buf.size());
  if (n > 0) return static_cast<std::size_t>(n);
  // End-of-file comes only after every pending byte was read, so no byte is lost to it.
  if (n == 0) return error(std::errc::no_such_device);
  if (errno == EAGAIN || errno == EINTR) return std::size_t{0};
  return errno_error();
}

std::unique_ptr<TermiosPort> TermiosPort::open(const std::string& path,
                                               const SerialPortOptions& options) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) fail(errno, path, "cannot open");
  return adopt(fd, path, options);
}

std::unique_ptr<TermiosPort> TermiosPort::adopt(int fd, std::string name,
                                                const SerialPortOptions& options) {
  // Own the descriptor first so that a configuration failure closes it.
  std::unique_ptr<TermiosPort> port(new TermiosPort(fd, std::move(name)));
  const int fl = fcntl(fd, F_GETFL);
  if (fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) != 0) fail(errno, port->name_, "fcntl");
  configure(fd, port->name_, options);
  return port;
}

TermiosPort::~TermiosPort() {
  if (fd_ >= 0) ::close(fd_);
}

Result<std::size_t> TermiosPort::read(std::span<std::uint8_t> buf) {
  return read_nonblocking(fd_, buf);
}

Result<std::size_t> TermiosPort::write(std::span<const std::uint8_t> data) {
  const ssize_t n = ::write(fd_, data.data(), data.size());
  if (n >= 0) return static_cast<std::size_t>(n);
  if (errno == EAGAIN || errno == EINTR) return std::size_t{0};
  return errno_error();
}

}  // namespace quatd::drivers::serial
