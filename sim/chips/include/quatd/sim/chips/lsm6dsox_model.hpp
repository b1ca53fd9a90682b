// SPDX-License-Identifier: MIT
// Register model of the ST LSM6DSOX: SW_RESET, ODR / full-scale codes with ST's sensitivities,
// data and temperature registers, the tagged FIFO (a gyro word then an accel word per sample,
// continuous mode overwriting the oldest, FIFO_OVR_IA) and gyro data-ready on INT1.
#pragma once

#include "quatd/sim/chips/register_model.hpp"

namespace quatd::sim {

class Lsm6dsoxModel final : public RegisterModel {
 public:
  Lsm6dsoxModel(const drivers::Clock& clock, SampleFeed feed, ModelParams params = {});

 protected:
  [[nodiscard]] std::array<std::uint8_t, 256> reset_values() const override;
  [[nodiscard]] std::uint8_t who_am_i_register() const override { return 0x0F; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  [[nodiscard]] std::size_t fifo_capacity() const override { return 3072 / 14 * 14; }
  [[nodiscard]] bool fifo_stop_on_full() const override { return false; }
  void fifo_frame(const drivers::Sample& s, std::vector<std::uint8_t>& frame) override;
  [[nodiscard]] std::optional<std::uint8_t> fifo_data_register() const override { return 0x78; }
  void latch_data_registers(const drivers::Sample& s) override;
  [[nodiscard]] bool data_ready_enabled() const override;
  std::optional<std::uint8_t> on_read(std::uint8_t reg) override;
  void on_write(std::uint8_t reg, std::uint8_t value) override;
  void on_fifo_overflow() override { overrun_ = true; }

 private:
  bool overrun_ = false;
  std::uint8_t tag_count_ = 0;
};

}  // namespace quatd::sim
