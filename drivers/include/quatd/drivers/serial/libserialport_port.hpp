// SPDX-License-Identifier: MIT
// LibserialportPort: a SerialPort over libserialport 0.1.1, for real serial devices.
#pragma once

#include <memory>
#include <string>

#include "quatd/drivers/serial/serial_port_options.hpp"

struct sp_port;

namespace quatd::drivers::serial {

class LibserialportPort final : public SerialPort {
 public:
  /// Opens and configures `path`. Throws std::system_error naming the path and libserialport's
  /// message; the code is ENODEV when libserialport does not know the device (e.g. a pty).
  static std::unique_ptr<LibserialportPort> open(const std::string& path,
                                                 const SerialPortOptions& options);
  ~LibserialportPort() override;
  LibserialportPort(const LibserialportPort&) = delete;
  LibserialportPort& operator=(const LibserialportPort&) = delete;

  [[nodiscard]] int fd() const noexcept override { return fd_; }
  Result<std::size_t> read(std::span<std::uint8_t> buf) override;
  Result<std::size_t> write(std::span<const std::uint8_t> data) override;
  [[nodiscard]] std::string describe() const override { return name_ + " (libserialport)"; }

 private:
  LibserialportPort(sp_port* port, int fd, std::string name)
      : port_(port), fd_(fd), name_(std::move(name)) {}
  sp_port* port_;
  int fd_;
  std::string name_;
};

}  // namespace quatd::drivers::serial
