// SPDX-License-Identifier: MIT
// Register model of the Bosch BMI160: CMD soft reset / power modes (accel normal after 3.8 ms,
// gyro after 80 ms, seen in PMU_STATUS), ODR and range codes, data and temperature registers,
// a 1024-byte FIFO of headerless gyro + accel frames that overwrites its oldest data when full.
#pragma once

#include <limits>

#include "quatd/sim/chips/register_model.hpp"

namespace quatd::sim {

class Bmi160Model final : public RegisterModel {
 public:
  Bmi160Model(const drivers::Clock& clock, SampleFeed feed, ModelParams params = {});

 protected:
  [[nodiscard]] std::array<std::uint8_t, 256> reset_values() const override;
  [[nodiscard]] std::uint8_t who_am_i_register() const override { return 0x00; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  [[nodiscard]] std::size_t fifo_capacity() const override { return 1024; }
  [[nodiscard]] bool fifo_stop_on_full() const override { return false; }
  void fifo_frame(const drivers::Sample& s, std::vector<std::uint8_t>& frame) override;
  [[nodiscard]] std::optional<std::uint8_t> fifo_data_register() const override { return 0x24; }
  void latch_data_registers(const drivers::Sample& s) override;
  [[nodiscard]] bool data_ready_enabled() const override;
  std::optional<std::uint8_t> on_read(std::uint8_t reg) override;
  void on_write(std::uint8_t reg, std::uint8_t value) override;

 private:
  static constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
  std::int64_t acc_normal_at_ = kNever;
  std::int64_t gyr_normal_at_ = kNever;
};

}  // namespace quatd::sim
