// SPDX-License-Identifier: MIT
// Register model of the TDK ICM-42688-P (bank 0): soft reset with RESET_DONE, ODR and full-scale
// codes, data registers, 16-byte FIFO packets (packet 3) in bypass / stream / stop-on-full
// modes with FIFO_FULL, and UI data-ready on INT1.
#pragma once

#include "quatd/sim/chips/register_model.hpp"

namespace quatd::sim {

class Icm42688pModel final : public RegisterModel {
 public:
  Icm42688pModel(const drivers::Clock& clock, SampleFeed feed, ModelParams params = {});

 protected:
  [[nodiscard]] std::array<std::uint8_t, 256> reset_values() const override;
  [[nodiscard]] std::uint8_t who_am_i_register() const override { return 0x75; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  [[nodiscard]] std::size_t fifo_capacity() const override { return 2048; }
  [[nodiscard]] bool fifo_stop_on_full() const override;
  void fifo_frame(const drivers::Sample& s, std::vector<std::uint8_t>& frame) override;
  [[nodiscard]] std::optional<std::uint8_t> fifo_data_register() const override { return 0x30; }
  void latch_data_registers(const drivers::Sample& s) override;
  [[nodiscard]] bool data_ready_enabled() const override;
  std::optional<std::uint8_t> on_read(std::uint8_t reg) override;
  void on_write(std::uint8_t reg, std::uint8_t value) override;
  void on_fifo_overflow() override;
};

}  // namespace quatd::sim
