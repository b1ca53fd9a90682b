// SPDX-License-Identifier: MIT
// LinuxI2cAdapter: an I2cAdapter over /dev/i2c-N (i2c-dev), using I2C_RDWR combined
// write-then-read transfers (repeated start, one STOP) so a register read is one transaction.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "quatd/drivers/register_bus.hpp"

namespace quatd::drivers::linux_io {

class LinuxI2cAdapter final : public I2cAdapter {
 public:
  /// i2c-dev refuses messages longer than this (docs/driver-sources.md §3.1, LNX-I2C ✔).
  static constexpr std::size_t kMaxMessageBytes = 8192;

  /// Opens the bus and checks I2C_FUNCS for plain I2C transfers. Throws std::system_error whose
  /// message names the path: ENOENT (no such bus), EACCES (permissions: add the user to the
  /// i2c group), ENOTTY ("not an I2C adapter"), EOPNOTSUPP (adapter lacks I2C_FUNC_I2C, e.g.
  /// an SMBus-only controller).
  /// `max_read_bytes` splits long reads into chunks (some adapters cap a message lower than
  /// i2c-dev does); each chunk continues at reg + offset, which suits auto-incrementing
  /// register blocks; FIFO drivers keep their bursts within it.
  explicit LinuxI2cAdapter(std::string path, std::size_t max_read_bytes = kMaxMessageBytes);
  ~LinuxI2cAdapter() override;
  LinuxI2cAdapter(const LinuxI2cAdapter&) = delete;
  LinuxI2cAdapter& operator=(const LinuxI2cAdapter&) = delete;

  /// Addresses are 7-bit (0x03..0x77); others give EINVAL. Never touches the bus.
  Result<std::unique_ptr<RegisterBus>> device(std::uint8_t address) override;
  [[nodiscard]] std::string describe() const override { return path_; }
  /// The I2C_FUNCS mask the adapter reported.
  [[nodiscard]] unsigned long functionality() const noexcept { return funcs_; }

 private:
  struct Fd;
  std::string path_;
  std::size_t max_read_bytes_;
  std::shared_ptr<Fd> fd_;
  unsigned long funcs_ = 0;
};

}  // namespace quatd::drivers::linux_io
