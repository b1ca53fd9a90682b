// SPDX-License-Identifier: MIT
// RegisterBus: the register-level bus a chip driver talks through (I2C today, SPI later).
// Chip drivers receive one; the Linux i2c-dev implementation and sim's chip models both
// implement it, so the same driver code runs against hardware and against fakes.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "quatd/drivers/result.hpp"

namespace quatd::drivers {

/// One device on a bus (one I2C address).
class RegisterBus {
 public:
  virtual ~RegisterBus() = default;
  /// Reads out.size() bytes starting at `reg` (auto-increment) in one combined transfer.
  virtual Result<void> read(std::uint8_t reg, std::span<std::uint8_t> out) = 0;
  /// Writes data starting at `reg`.
  virtual Result<void> write(std::uint8_t reg, std::span<const std::uint8_t> data) = 0;
  /// "/dev/i2c-1@0x68".
  [[nodiscard]] virtual std::string describe() const = 0;

  Result<std::uint8_t> read_u8(std::uint8_t reg) {
    std::uint8_t v = 0;
    auto r = read(reg, std::span<std::uint8_t>(&v, 1));
    if (!r) return tl::unexpected(r.error());
    return v;
  }
  Result<void> write_u8(std::uint8_t reg, std::uint8_t value) {
    return write(reg, std::span<const std::uint8_t>(&value, 1));
  }
};

/// A whole bus: hands out devices by address (for probing, and for chips with a second die
/// such as the AK8963 inside an MPU-9250).
class I2cAdapter {
 public:
  virtual ~I2cAdapter() = default;
  virtual Result<std::unique_ptr<RegisterBus>> device(std::uint8_t address) = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

}  // namespace quatd::drivers
