// SPDX-License-Identifier: MIT
// SerialPort: a byte stream to a serial IMU. libserialport serves real ports; a plain termios
// descriptor serves pseudo-terminals (which libserialport 0.1.1 refuses).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "quatd/drivers/result.hpp"

namespace quatd::drivers {

class SerialPort {
 public:
  virtual ~SerialPort() = default;
  /// Readable when bytes (or a hang-up) are waiting.
  [[nodiscard]] virtual int fd() const noexcept = 0;
  /// Reads what is waiting without blocking: 0 when nothing; an error (e.g. ENODEV, EIO) when
  /// the device has gone away.
  virtual Result<std::size_t> read(std::span<std::uint8_t> buf) = 0;
  virtual Result<std::size_t> write(std::span<const std::uint8_t> data) = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

}  // namespace quatd::drivers
