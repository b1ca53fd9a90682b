// SPDX-License-Identifier: MIT
// Mpu6xxx: the InvenSense MPU-6050 / MPU-6500 / MPU-9250 / MPU-9255 driver (one driver, the
// WHO_AM_I value selects the variant), reading accel + temperature + gyro frames from the FIFO,
// and on the MPU-9250/9255 the AK8963 magnetometer through the I2C bypass.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "quatd/drivers/chips/mpu6xxx/mpu6xxx_registers.hpp"
#include "quatd/drivers/i2c/chip_driver.hpp"
#include "quatd/drivers/i2c/chip_probe.hpp"
#include "quatd/drivers/i2c/register_config.hpp"

namespace quatd::drivers::chips {

/// Register values derived from the options (all codes as in mpu6xxx_registers.hpp).
struct Mpu6xxxSettings {
  bool mpu6500_family = false;    ///< 6500/9250/9255: ACCEL_CONFIG2 and CONFIG.FIFO_MODE exist
  std::uint8_t dlpf_cfg = 1;      ///< CONFIG.DLPF_CFG 1..6 (DLPF on: 1 kHz internal rate)
  std::uint8_t smplrt_div = 0;    ///< rate = 1 kHz / (1 + SMPLRT_DIV)
  std::uint8_t gyro_fs_sel = 3;   ///< 0..3 = ±250..±2000 dps
  std::uint8_t accel_fs_sel = 3;  ///< 0..3 = ±2..±16 g
  bool bypass = false;            ///< INT_PIN_CFG.BYPASS_EN (AK8963 on the host bus)
  bool data_ready = false;        ///< INT_ENABLE.DATA_RDY_EN (active-high 50 µs pulse)
};

/// The configuration table for `s` (constexpr: the default table is checked at compile time).
constexpr i2c::ConfigTable mpu6xxx_configuration(const Mpu6xxxSettings& s);

/// Checks `options` against what the part can do; throws drivers::UriError naming the key.
Mpu6xxxSettings mpu6xxx_settings(const i2c::ChipIdentity& id, const i2c::ChipOptions& options);

/// Gyro low-pass bandwidths of DLPF_CFG 1..6, Hz (6050 / 6500 family; docs/driver-sources.md §1.2
/// ◐).
inline constexpr double kMpu6050GyroBandwidthHz[7] = {256, 188, 98, 42, 20, 10, 5};
inline constexpr double kMpu6500GyroBandwidthHz[7] = {250, 184, 92, 41, 20, 10, 5};

class Mpu6xxx final : public i2c::ChipDriver {
 public:
  /// `id` is the probed part; `adapter` is asked for the AK8963 at 0x0C on 9250/9255 when
  /// options.mag. Throws drivers::UriError for options the part cannot do.
  Mpu6xxx(std::unique_ptr<RegisterBus> bus, const i2c::ChipIdentity& id, I2cAdapter& adapter,
          const i2c::ChipOptions& options, std::shared_ptr<spdlog::logger> logger);

  [[nodiscard]] std::string_view part() const override { return id_.part; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  void extra_counters(std::vector<Counter>& out) const override;
  [[nodiscard]] const Mpu6xxxSettings& settings() const noexcept { return settings_; }
  /// True while the AK8963 is configured and read.
  [[nodiscard]] bool magnetometer_active() const noexcept { return mag_active_; }

 protected:
  Result<void> start_reset() override;
  [[nodiscard]] std::int64_t reset_wait_ns() const override;
  Result<bool> reset_complete() override;
  [[nodiscard]] std::span<const i2c::RegisterSetting> configuration() const override;
  Result<std::int64_t> start_streaming(std::int64_t now_ns) override;
  Result<void> read_fifo(std::int64_t now_ns, std::vector<Sample>& out) override;
  Result<void> discard_fifo() override;

 private:
  void start_magnetometer();
  void read_magnetometer(std::int64_t now_ns, std::vector<Sample>& out, std::size_t first_new);

  const i2c::ChipIdentity& id_;
  Mpu6xxxSettings settings_;
  i2c::ConfigTable table_;
  std::size_t fifo_size_;
  double gyro_scale_;   // rad/s per LSB
  double accel_scale_;  // m/s² per LSB
  double temp_sensitivity_;
  double temp_offset_;
  std::vector<std::uint8_t> buf_;

  std::unique_ptr<RegisterBus> mag_bus_;
  bool mag_active_ = false;
  double mag_adjust_[3] = {1.0, 1.0, 1.0};
  std::int64_t next_mag_ns_ = 0;
  std::uint64_t mag_errors_ = 0;
  std::uint64_t mag_overflow_ = 0;
};

// --- constexpr table -------------------------------------------------------------------------

constexpr i2c::ConfigTable mpu6xxx_configuration(const Mpu6xxxSettings& s) {
  using namespace mpu6xxx;
  i2c::ConfigTable t;
  // Wake with the gyro PLL as clock (LNX-MPU, PX4-6500 ✔); all sensors out of standby.
  t.add({reg::PWR_MGMT_1, PWR_MGMT_1_CLKSEL_PLL,
         static_cast<std::uint8_t>(PWR_MGMT_1_H_RESET | PWR_MGMT_1_SLEEP | PWR_MGMT_1_CYCLE |
                                   PWR_MGMT_1_TEMP_DIS | 0x06)});
  t.add({reg::PWR_MGMT_2, 0x00, PWR_MGMT_2_STBY_MASK});
  const std::uint8_t dlpf = static_cast<std::uint8_t>(s.dlpf_cfg & CONFIG_DLPF_CFG_MASK);
  // EXT_SYNC_SET [5:3] off; on the 6500 family FIFO_MODE = stop when full, so a full FIFO keeps
  // whole frames (PX4-6500 ✔); on the 6050 bit 6 is reserved and left alone.
  t.add({reg::CONFIG, static_cast<std::uint8_t>(dlpf | (s.mpu6500_family ? CONFIG_FIFO_MODE : 0)),
         static_cast<std::uint8_t>(0x38 | (CONFIG_DLPF_CFG_MASK & ~dlpf))});
  t.add({reg::SMPLRT_DIV, s.smplrt_div, static_cast<std::uint8_t>(~s.smplrt_div)});
  const std::uint8_t gfs = static_cast<std::uint8_t>(s.gyro_fs_sel << GYRO_CONFIG_FS_SEL_SHIFT);
  t.add({reg::GYRO_CONFIG, gfs,
         static_cast<std::uint8_t>(0xE0 | (GYRO_CONFIG_FS_SEL_MASK & ~gfs) |
                                   (s.mpu6500_family ? GYRO_CONFIG_FCHOICE_B_MASK : 0))});
  const std::uint8_t afs = static_cast<std::uint8_t>(s.accel_fs_sel << ACCEL_CONFIG_AFS_SEL_SHIFT);
  t.add({reg::ACCEL_CONFIG, afs,
         static_cast<std::uint8_t>(0xE0 | (ACCEL_CONFIG_AFS_SEL_MASK & ~afs))});
  if (s.mpu6500_family) {
    // Kernel writes the gyro DLPF code to the accel DLPF too (LNX-MPU ✔).
    t.add({reg::ACCEL_CONFIG2, dlpf,
           static_cast<std::uint8_t>(ACCEL_CONFIG2_FCHOICE_B |
                                     (ACCEL_CONFIG2_A_DLPF_CFG_MASK & ~dlpf))});
  }
  t.add({reg::FIFO_EN,
         static_cast<std::uint8_t>(FIFO_EN_TEMP_OUT | FIFO_EN_XG | FIFO_EN_YG | FIFO_EN_ZG |
                                   FIFO_EN_ACCEL),
         FIFO_EN_SLV_MASK});
  // Active high, push-pull, 50 µs pulse: a rising edge per sample (kernel's rising-edge setting
  // = 0x00, LNX-MPU ✔).
  t.add({reg::INT_PIN_CFG, static_cast<std::uint8_t>(s.bypass ? INT_PIN_CFG_BYPASS_EN : 0),
         static_cast<std::uint8_t>(INT_PIN_CFG_ACTL | INT_PIN_CFG_OPEN | INT_PIN_CFG_LATCH_INT_EN |
                                   INT_PIN_CFG_INT_ANYRD_2CLEAR |
                                   (s.bypass ? 0 : INT_PIN_CFG_BYPASS_EN))});
  t.add({reg::INT_ENABLE, static_cast<std::uint8_t>(s.data_ready ? INT_ENABLE_DATA_RDY_EN : 0),
         static_cast<std::uint8_t>(s.data_ready ? 0xFE : 0xFF)});
  // FIFO on; I2C master off (the bypass needs it off); I2C_IF_DIS is SPI-only and must stay 0.
  t.add({reg::USER_CTRL, USER_CTRL_FIFO_EN,
         static_cast<std::uint8_t>(USER_CTRL_I2C_MST_EN | USER_CTRL_I2C_IF_DIS)});
  return t;
}

}  // namespace quatd::drivers::chips
