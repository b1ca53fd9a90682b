// SPDX-License-Identifier: MIT
// Register model of the ST LSM6DS3 / LSM6DSL: SW_RESET, ODR / full-scale codes with ST's
// sensitivities, data and temperature registers, the untagged pattern FIFO (gyro x, y, z then
// accel x, y, z words per sample when both are undecimated; FIFO_STATUS1..4 with the unread
// count in 16-bit words and the pattern index; continuous mode overwriting the oldest, OVER_RUN)
// and the FIFO-threshold interrupt on INT1.
#pragma once

#include "quatd/sim/chips/register_model.hpp"

namespace quatd::sim {

enum class Lsm6ds3Variant {
  kLsm6ds3,  ///< WHO_AM_I 0x69, 8 KiB FIFO, DIFF_FIFO 12 bits, T = raw/16 + 25
  kLsm6dsl,  ///< WHO_AM_I 0x6A, 4 KiB FIFO, DIFF_FIFO 11 bits, T = raw/256 + 25
};

class Lsm6ds3Model final : public RegisterModel {
 public:
  Lsm6ds3Model(Lsm6ds3Variant variant, const drivers::Clock& clock, SampleFeed feed,
               ModelParams params = {});

  /// Reads `words` 16-bit words out of the FIFO now, leaving the read position inside a
  /// pattern, as a continuous-mode overwrite or a lost read would.
  void skip_fifo_words(std::size_t words);

 protected:
  [[nodiscard]] std::array<std::uint8_t, 256> reset_values() const override;
  [[nodiscard]] std::uint8_t who_am_i_register() const override { return 0x0F; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  [[nodiscard]] std::size_t fifo_capacity() const override;
  [[nodiscard]] bool fifo_stop_on_full() const override { return false; }
  void fifo_frame(const drivers::Sample& s, std::vector<std::uint8_t>& frame) override;
  [[nodiscard]] std::optional<std::uint8_t> fifo_data_register() const override { return 0x3E; }
  void latch_data_registers(const drivers::Sample& s) override;
  [[nodiscard]] bool data_ready_enabled() const override;
  std::optional<std::uint8_t> on_read(std::uint8_t reg) override;
  void on_write(std::uint8_t reg, std::uint8_t value) override;
  void on_fifo_overflow() override { overrun_ = true; }

 private:
  [[nodiscard]] std::size_t frame_bytes() const;
  [[nodiscard]] std::size_t threshold_words() const;

  Lsm6ds3Variant variant_;
  bool overrun_ = false;
};

}  // namespace quatd::sim
