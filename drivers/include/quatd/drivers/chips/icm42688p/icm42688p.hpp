// SPDX-License-Identifier: MIT
// Icm42688p: the TDK ICM-42688-P driver, reading 16-byte accel + gyro FIFO packets (packet 3)
// in STOP-on-FULL mode, data-ready on INT1 as a rising-edge pulse.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "quatd/drivers/chips/icm42688p/icm42688p_registers.hpp"
#include "quatd/drivers/i2c/chip_driver.hpp"
#include "quatd/drivers/i2c/register_config.hpp"

namespace quatd::drivers::chips {

struct Icm42688pSettings {
  std::uint8_t odr_code = 6;      ///< GYRO/ACCEL_CONFIG0 ODR (6 = 1 kHz)
  double rate_hz = 1000.0;        ///< the rate of odr_code
  std::uint8_t gyro_fs_sel = 0;   ///< 0..7 = ±2000 .. ±15.625 dps
  std::uint8_t accel_fs_sel = 0;  ///< 0..3 = ±16 .. ±2 g
  std::uint8_t filter_bw = 0;     ///< GYRO_ACCEL_CONFIG0 UI filter BW code, both nibbles
  bool data_ready = false;        ///< INT_SOURCE0.UI_DRDY_INT1_EN
};

constexpr i2c::ConfigTable icm42688p_configuration(const Icm42688pSettings& s);

/// Throws drivers::UriError naming the key when the part cannot do an option.
Icm42688pSettings icm42688p_settings(const i2c::ChipOptions& options);

class Icm42688p final : public i2c::ChipDriver {
 public:
  Icm42688p(std::unique_ptr<RegisterBus> bus, const i2c::ChipOptions& options,
            std::shared_ptr<spdlog::logger> logger);

  [[nodiscard]] std::string_view part() const override { return "ICM-42688-P"; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  void extra_counters(std::vector<Counter>& out) const override;
  [[nodiscard]] const Icm42688pSettings& settings() const noexcept { return settings_; }

 protected:
  Result<void> start_reset() override;
  [[nodiscard]] std::int64_t reset_wait_ns() const override;
  Result<bool> reset_complete() override;
  [[nodiscard]] std::span<const i2c::RegisterSetting> configuration() const override;
  Result<std::int64_t> start_streaming(std::int64_t now_ns) override;
  Result<void> read_fifo(std::int64_t now_ns, std::vector<Sample>& out) override;
  Result<void> discard_fifo() override;

 private:
  Icm42688pSettings settings_;
  i2c::ConfigTable table_;
  double gyro_scale_;
  double accel_scale_;
  std::vector<std::uint8_t> buf_;
  std::uint64_t invalid_packets_ = 0;
};

constexpr i2c::ConfigTable icm42688p_configuration(const Icm42688pSettings& s) {
  using namespace icm42688p;
  i2c::ConfigTable t;
  // Big-endian data and byte counts (the reset values; pinned so a changed chip is noticed).
  t.add(
      {reg::INTF_CONFIG0,
       static_cast<std::uint8_t>(INTF_CONFIG0_FIFO_COUNT_ENDIAN | INTF_CONFIG0_SENSOR_DATA_ENDIAN),
       INTF_CONFIG0_FIFO_COUNT_REC});
  t.add({reg::PWR_MGMT0,
         static_cast<std::uint8_t>(PWR_MGMT0_GYRO_MODE_LOW_NOISE | PWR_MGMT0_ACCEL_MODE_LOW_NOISE),
         static_cast<std::uint8_t>(PWR_MGMT0_TEMP_DIS | PWR_MGMT0_IDLE)});
  const std::uint8_t odr = static_cast<std::uint8_t>(s.odr_code & CONFIG0_ODR_MASK);
  const std::uint8_t gfs = static_cast<std::uint8_t>(s.gyro_fs_sel << CONFIG0_FS_SEL_SHIFT);
  t.add({reg::GYRO_CONFIG0, static_cast<std::uint8_t>(gfs | odr),
         static_cast<std::uint8_t>(~(gfs | odr) & (CONFIG0_FS_SEL_MASK | CONFIG0_ODR_MASK))});
  const std::uint8_t afs = static_cast<std::uint8_t>(s.accel_fs_sel << CONFIG0_FS_SEL_SHIFT);
  t.add({reg::ACCEL_CONFIG0, static_cast<std::uint8_t>(afs | odr),
         static_cast<std::uint8_t>(~(afs | odr) & (CONFIG0_FS_SEL_MASK | CONFIG0_ODR_MASK))});
  const std::uint8_t bw =
      static_cast<std::uint8_t>((s.filter_bw & 0x0F) << 4 | (s.filter_bw & 0x0F));
  t.add({reg::GYRO_ACCEL_CONFIG0, bw, static_cast<std::uint8_t>(~bw)});
  // STOP-on-FULL keeps whole packets when the reader falls behind (PX4-42688 ✔).
  t.add({reg::FIFO_CONFIG, FIFO_CONFIG_MODE_STOP_ON_FULL, 0x00});
  t.add({reg::FIFO_CONFIG1,
         static_cast<std::uint8_t>(FIFO_CONFIG1_TEMP_EN | FIFO_CONFIG1_GYRO_EN |
                                   FIFO_CONFIG1_ACCEL_EN),
         static_cast<std::uint8_t>(FIFO_CONFIG1_HIRES_EN | FIFO_CONFIG1_WM_GT_TH)});
  // INT1 push-pull, active high, pulsed: a rising edge per sample.
  t.add({reg::INT_CONFIG,
         static_cast<std::uint8_t>(INT_CONFIG_INT1_DRIVE_CIRCUIT | INT_CONFIG_INT1_POLARITY),
         INT_CONFIG_INT1_MODE});
  t.add({reg::INT_CONFIG1, 0x00, INT_CONFIG1_INT_ASYNC_RESET});
  t.add({reg::INT_SOURCE0,
         static_cast<std::uint8_t>(s.data_ready ? INT_SOURCE0_UI_DRDY_INT1_EN : 0),
         static_cast<std::uint8_t>(INT_SOURCE0_FIFO_THS_INT1_EN | INT_SOURCE0_FIFO_FULL_INT1_EN |
                                   INT_SOURCE0_RESET_DONE_INT1_EN |
                                   (s.data_ready ? 0 : INT_SOURCE0_UI_DRDY_INT1_EN))});
  return t;
}

}  // namespace quatd::drivers::chips
