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
  /// Non-blocking. Errors: EIO (the other side of a pty closed), ENODEV (POLLHUP, or repeated
  /// end-of-file while the descriptor reports readable).
  Result<std::size_t> read(std::span<std::uint8_t> buf) override;
  /// Non-blocking; returns the bytes accepted (0 when the output buffer is full).
  Result<std::size_t> write(std::span<const std::uint8_t> data) override;
  [[nodiscard]] std::string describe() const override { return name_ + " (termios)"; }

 private:
  TermiosPort(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  int fd_;
  std::string name_;
  int zero_reads_ = 0;
};

/// The non-blocking read with hang-up detection shared by both backends: POLLHUP or
/// `kMaxEmptyReads` consecutive end-of-file reads while readable count as a hang-up (ENODEV).
/// `raw_read` does the actual non-blocking read (0 = nothing waiting or end-of-file).
constexpr int kMaxEmptyReads = 3;
using RawRead = Result<std::size_t> (*)(void* context, std::span<std::uint8_t> buf);
Result<std::size_t> read_with_hangup_check(int fd, std::span<std::uint8_t> buf, int& zero_reads,
                                           RawRead raw_read, void* context);

}  // namespace quatd::drivers::serial
