// SPDX-License-Identifier: MIT
// TermiosPort: a SerialPort over a plain file descriptor configured with termios (raw mode).
#pragma once

#include <memory>
#include <string>

#include "quatd/drivers/serial/serial_port_options.hpp"

namespace quatd::drivers::serial {

class TermiosPort final : public SerialPort {
 public:
  /// Opens `path` (O_RDWR | O_NOCTTY | O_NONBLOCK) and configures it. Throws std::system_error
  /// ("serial port PATH: what: system message").
  static std::unique_ptr<TermiosPort> open(const std::string& path,
                                           const SerialPortOptions& options);
  /// Takes ownership of an open terminal descriptor (e.g. from openpty()), configures it.
  static std::unique_ptr<TermiosPort> adopt(int fd, std::string name,
                                            const SerialPortOptions& options);
  ~TermiosPort() override;
  TermiosPort(const TermiosPort&) = delete;
  TermiosPort& operator=(const TermiosPort&) = delete;

  [[nodiscard]] int fd() const noexcept override { return fd_; }
  /// Non-blocking, one read(2). Errors: EIO (the other side of a pty closed), ENODEV
  /// (end-of-file: the terminal hung up).
  Result<std::size_t> read(std::span<std::uint8_t> buf) override;
  /// Non-blocking; returns the bytes accepted (0 when the output buffer is full).
  Result<std::size_t> write(std::span<const std::uint8_t> data) override;
  [[nodiscard]] std::string describe() const override { return name_ + " (termios)"; }

 private:
  TermiosPort(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  int fd_;
  std::string name_;
};

/// The read shared by both backends: one non-blocking read(2) of a terminal configured by
/// set_read_semantics(). Returns the bytes read, 0 when nothing is waiting (EAGAIN, EINTR);
/// end-of-file (a hung-up terminal: an unplugged USB adapter) is the error ENODEV, after every
/// pending byte was read; other errors (EIO: a pty whose master closed) as read(2) gave them.
Result<std::size_t> read_nonblocking(int fd, std::span<std::uint8_t> buf);
/// VMIN=1, VTIME=0 and O_NONBLOCK on an open terminal: a quiet line then reads EAGAIN and
/// end-of-file means a hang-up, so read_nonblocking() needs no poll(2). Throws
/// std::system_error naming `path`.
void set_read_semantics(int fd, const std::string& path);

}  // namespace quatd::drivers::serial
