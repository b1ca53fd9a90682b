// SPDX-License-Identifier: MIT
// Bmi160: the Bosch BMI160 driver, reading headerless gyro + accel frames from the FIFO, the
// temperature register every 100 ms, data-ready on INT1 as a rising-edge pulse.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "quatd/drivers/chips/bmi160/bmi160_registers.hpp"
#include "quatd/drivers/i2c/chip_driver.hpp"
#include "quatd/drivers/i2c/register_config.hpp"

namespace quatd::drivers::chips {

struct Bmi160Settings {
  std::uint8_t odr_code = 0x0B;  ///< 800 Hz
  double rate_hz = 800.0;
  std::uint8_t acc_range = 0x0C;  ///< ACC_RANGE code (0x03/0x05/0x08/0x0C = ±2/4/8/16 g)
  std::uint8_t gyr_range = 0x00;  ///< GYR_RANGE code (0..4 = ±2000..±125 dps)
  int accel_fs_g = 16;
  int gyro_fs_dps = 2000;
  std::uint8_t acc_bwp = 0x02;  ///< ACC_CONF acc_bwp [6:4]: 2 normal, 1 OSR2, 0 OSR4
  std::uint8_t gyr_bwp = 0x02;  ///< GYR_CONF gyr_bwp [5:4]: 2 normal, 1 OSR2, 0 OSR4
  bool data_ready = false;
};

constexpr i2c::ConfigTable bmi160_configuration(const Bmi160Settings& s);

/// Throws drivers::UriError naming the key. `lpf` (Hz, 0 = normal filter) picks the widest of
/// the rate's three bandwidths (normal ≈ ODR·0.4, OSR2 half that, OSR4 a quarter) not above it,
/// for accel and gyro alike; a request below the OSR4 bandwidth is rejected.
Bmi160Settings bmi160_settings(const i2c::ChipOptions& options);

class Bmi160 final : public i2c::ChipDriver {
 public:
  Bmi160(std::unique_ptr<RegisterBus> bus, const i2c::ChipOptions& options,
         std::shared_ptr<spdlog::logger> logger);

  [[nodiscard]] std::string_view part() const override { return "BMI160"; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  [[nodiscard]] const Bmi160Settings& settings() const noexcept { return settings_; }

 protected:
  Result<void> start_reset() override;
  [[nodiscard]] std::int64_t reset_wait_ns() const override;
  /// Also powers the sensors up (CMD accel normal, then gyro normal), polled until PMU_STATUS
  /// reports both normal: register writes in suspend mode need 450 µs gaps, so configuration
  /// comes after.
  Result<bool> reset_complete() override;
  [[nodiscard]] std::span<const i2c::RegisterSetting> configuration() const override;
  Result<std::int64_t> start_streaming(std::int64_t now_ns) override;
  Result<void> read_fifo(std::int64_t now_ns, std::vector<Sample>& out) override;
  Result<void> discard_fifo() override;

 private:
  Bmi160Settings settings_;
  i2c::ConfigTable table_;
  double gyro_scale_;
  double accel_scale_;
  int power_step_ = 0;
  std::optional<double> temp_c_;
  std::int64_t next_temp_ns_ = 0;
  std::vector<std::uint8_t> buf_;
};

constexpr i2c::ConfigTable bmi160_configuration(const Bmi160Settings& s) {
  using namespace bmi160;
  i2c::ConfigTable t;
  const std::uint8_t odr = static_cast<std::uint8_t>(s.odr_code & CONF_ODR_MASK);
  const std::uint8_t acc_bwp =
      static_cast<std::uint8_t>((s.acc_bwp << ACC_CONF_BWP_SHIFT) & ACC_CONF_BWP_MASK);
  t.add({reg::ACC_CONF, static_cast<std::uint8_t>(acc_bwp | odr),
         static_cast<std::uint8_t>(ACC_CONF_US | (ACC_CONF_BWP_MASK & ~acc_bwp) |
                                   (CONF_ODR_MASK & ~odr))});
  t.add({reg::ACC_RANGE, s.acc_range, static_cast<std::uint8_t>(0x0F & ~s.acc_range)});
  const std::uint8_t gyr_bwp =
      static_cast<std::uint8_t>((s.gyr_bwp << GYR_CONF_BWP_SHIFT) & GYR_CONF_BWP_MASK);
  t.add({reg::GYR_CONF, static_cast<std::uint8_t>(gyr_bwp | odr),
         static_cast<std::uint8_t>((GYR_CONF_BWP_MASK & ~gyr_bwp) | (CONF_ODR_MASK & ~odr))});
  t.add({reg::GYR_RANGE, s.gyr_range, static_cast<std::uint8_t>(0x07 & ~s.gyr_range)});
  // Headerless gyro + accel frames (12 bytes); no sensortime, no tags.
  t.add({reg::FIFO_CONFIG_1, static_cast<std::uint8_t>(FIFO_CONFIG_1_GYR_EN | FIFO_CONFIG_1_ACC_EN),
         static_cast<std::uint8_t>(FIFO_CONFIG_1_MAG_EN | FIFO_CONFIG_1_HEADER_EN |
                                   FIFO_CONFIG_1_TAG_INT1_EN | FIFO_CONFIG_1_TAG_INT2_EN |
                                   FIFO_CONFIG_1_TIME_EN)});
  // INT1: output enabled, push-pull, active high, edge (pulse) — the kernel's "rising" setting.
  t.add({reg::INT_OUT_CTRL,
         static_cast<std::uint8_t>(INT_OUT_CTRL_INT1_OUTPUT_EN | INT_OUT_CTRL_INT1_LVL |
                                   INT_OUT_CTRL_INT1_EDGE),
         INT_OUT_CTRL_INT1_OD});
  t.add({reg::INT_LATCH, 0x00, INT_LATCH_MODE_MASK});
  t.add({reg::INT_MAP_1, static_cast<std::uint8_t>(s.data_ready ? INT_MAP_1_INT1_DRDY : 0),
         static_cast<std::uint8_t>(s.data_ready ? 0x7F : 0xFF)});
  t.add({reg::INT_EN_1, static_cast<std::uint8_t>(s.data_ready ? INT_EN_1_DRDY_EN : 0),
         static_cast<std::uint8_t>(s.data_ready ? 0x60 : 0x70)});
  return t;
}

}  // namespace quatd::drivers::chips
