// SPDX-License-Identifier: MIT
// What the ST LSM6DSx family (LSM6DS3, LSM6DSL, LSM6DSO/DSOX) shares: the CTRL1_XL / CTRL2_G /
// CTRL3_C layout, ODR codes, output registers and ST's sensitivities, and the conversion of a raw
// gyro+accel set to SI. Values: docs/driver-sources.md §1.6 — ST lsm6dsox_reg.h and lsm6ds3_reg.h
// (ST-DSOX, ST-DS3 ✔), the Linux st_lsm6dsx driver's settings table (LNX-LSM ✔).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>

#include "quatd/drivers/i2c/chip_driver.hpp"
#include "quatd/drivers/sample.hpp"

namespace quatd::drivers::chips::st_lsm6dsx {

namespace reg {
inline constexpr std::uint8_t WHO_AM_I = 0x0F;
inline constexpr std::uint8_t CTRL1_XL = 0x10;  // ODR_XL [7:4], FS_XL [3:2]
inline constexpr std::uint8_t CTRL2_G = 0x11;   // ODR_G [7:4], FS_G [3:2], FS_125 b1
inline constexpr std::uint8_t CTRL3_C = 0x12;  // BOOT, BDU, H_LACTIVE, PP_OD, SIM, IF_INC, SW_RESET
inline constexpr std::uint8_t OUT_TEMP_L = 0x20;  // s16 LE
inline constexpr std::uint8_t OUTX_L_G = 0x22;    // gyro x, y, z s16 LE
inline constexpr std::uint8_t OUTX_L_A = 0x28;    // accel x, y, z s16 LE
}  // namespace reg

// CTRL3_C (same bits on DS3, DSL and DSO; ST-DS3, ST-DSOX ✔). BLE b1 exists on DS3/DSL only.
inline constexpr std::uint8_t CTRL3_C_BOOT = 1u << 7;
inline constexpr std::uint8_t CTRL3_C_BDU = 1u << 6;
inline constexpr std::uint8_t CTRL3_C_H_LACTIVE = 1u << 5;  // 1 = INT active low
inline constexpr std::uint8_t CTRL3_C_PP_OD = 1u << 4;      // 1 = open drain
inline constexpr std::uint8_t CTRL3_C_SIM = 1u << 3;
inline constexpr std::uint8_t CTRL3_C_IF_INC = 1u << 2;
inline constexpr std::uint8_t CTRL3_C_BLE = 1u << 1;  // DS3/DSL: 1 = MSB at the lower address
inline constexpr std::uint8_t CTRL3_C_SW_RESET = 1u << 0;
// CTRL1_XL / CTRL2_G
inline constexpr std::uint8_t CTRL_ODR_SHIFT = 4;
inline constexpr std::uint8_t CTRL_FS_SHIFT = 2;
inline constexpr std::uint8_t CTRL2_G_FS_125 = 1u << 1;

// INT1_CTRL 0x0D: INT1_DRDY_XL b0, INT1_DRDY_G b1 on every part (ST-DS3, ST-DSOX ✔).
inline constexpr std::uint8_t INT1_CTRL_DRDY_XL = 1u << 0;
inline constexpr std::uint8_t INT1_CTRL_DRDY_G = 1u << 1;
// FIFO_MODE [2:0] codes, in FIFO_CTRL5 (DS3/DSL) or FIFO_CTRL4 (DSO/DSOX): 0 bypass (empties
// the FIFO), 6 continuous (overwrites the oldest when full; ST "STREAM_MODE", LNX-LSM FIFO_CONT).
inline constexpr std::uint8_t FIFO_MODE_MASK = 0x07;
inline constexpr std::uint8_t FIFO_MODE_BYPASS = 0x00;
inline constexpr std::uint8_t FIFO_MODE_CONTINUOUS = 0x06;

/// ODR codes 1..10 of CTRL1_XL / CTRL2_G (LNX-LSM 1–6, ST-DSOX and ST-DS3 up to 10 ✔), Hz.
inline constexpr double ODR_HZ[11] = {0, 12.5, 26, 52, 104, 208, 416, 833, 1666, 3332, 6667};

/// Sensitivities (ST-DSOX, ST-DS3 lsm6ds3_from_fs*_to_m*, LNX-LSM fs_avl ✔): accel mg/LSB by FS_XL
/// code 0..3 (±2, ±16, ±4, ±8 g); gyro mdps/LSB for ±125, 250, 500, 1000, 2000 dps. Not full
/// scale / 32768: ±2000 dps is 70 mdps/LSB and ±16 g 0.488 mg/LSB.
inline constexpr double ACCEL_MG_PER_LSB[4] = {0.061, 0.488, 0.122, 0.244};
inline constexpr double GYRO_MDPS_PER_LSB[5] = {4.375, 8.75, 17.5, 35.0, 70.0};

/// T = raw / sensitivity + 25 °C on every part; the sensitivity differs (LSM6DS3 16, DSL and
/// DSO/DSOX 256 LSB/°C; ST-DS3, ST-DSOX ✔).
inline constexpr double TEMP_OFFSET = 25.0;

/// After SW_RESET the kernel waits 50 ms (LNX-LSM ✔).
inline constexpr std::int64_t RESET_WAIT_NS = 50'000'000;

/// The full-scale choice: CTRL1_XL FS_XL code and gyro index (0 = ±125 via FS_125, 1..4 =
/// ±250..±2000 dps).
struct Ranges {
  std::uint8_t accel_fs = 1;    ///< ±16 g
  std::uint8_t gyro_index = 4;  ///< ±2000 dps
};

/// Maps accel_range / gyro_range onto the codes; throws UriError naming the key and `part`.
Ranges choose_ranges(const i2c::ChipOptions& options, std::string_view part);

/// The index of `rate_hz` in ODR_HZ[1..max_code]; throws UriError listing the rates of `part`.
std::uint8_t choose_odr_code(double rate_hz, std::uint8_t max_code, std::string_view part);

constexpr std::uint8_t ctrl1_xl(std::uint8_t odr_code, const Ranges& r) {
  return static_cast<std::uint8_t>(odr_code << CTRL_ODR_SHIFT | r.accel_fs << CTRL_FS_SHIFT);
}
constexpr std::uint8_t ctrl2_g(std::uint8_t odr_code, const Ranges& r) {
  return static_cast<std::uint8_t>(
      odr_code << CTRL_ODR_SHIFT |
      (r.gyro_index == 0 ? CTRL2_G_FS_125 : (r.gyro_index - 1) << CTRL_FS_SHIFT));
}

constexpr std::int16_t le16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(p[1] << 8 | p[0]));
}

/// Raw gyro+accel counts to SI (rad/s, m/s²) with ST's sensitivities for `ranges`.
class Converter {
 public:
  explicit Converter(const Ranges& ranges);
  /// `raw` = gyro x, y, z then accel x, y, z counts; flags kSampleSaturated at the rails.
  [[nodiscard]] Sample sample(const std::int16_t (&raw)[6]) const;

 private:
  double gyro_scale_;   // rad/s per LSB
  double accel_scale_;  // m/s² per LSB
};

/// The steps every LSM6DSx driver takes the same way: SW_RESET through CTRL3_C (keeping IF_INC),
/// 50 ms wait, WHO_AM_I and SW_RESET-cleared check, and the temperature register every 100 ms.
class Lsm6dsxDriver : public i2c::ChipDriver {
 protected:
  /// `who_am_i`: the part's value at 0x0F; T = raw / `temp_lsb_per_c` + 25 °C.
  Lsm6dsxDriver(std::unique_ptr<RegisterBus> bus, std::shared_ptr<spdlog::logger> logger,
                std::uint8_t who_am_i, double temp_lsb_per_c);

  Result<void> start_reset() override;
  [[nodiscard]] std::int64_t reset_wait_ns() const override;
  Result<bool> reset_complete() override;

  /// Reads OUT_TEMP when 100 ms have passed since the last read (or `restart_temperature`).
  Result<void> update_temperature(std::int64_t now_ns);
  void restart_temperature(std::int64_t now_ns) noexcept { next_temp_ns_ = now_ns; }
  /// The last temperature read, °C (nullopt before the first).
  [[nodiscard]] std::optional<double> temperature_c() const noexcept { return temp_c_; }

 private:
  std::uint8_t who_am_i_;
  double temp_lsb_per_c_;
  std::optional<double> temp_c_;
  std::int64_t next_temp_ns_ = 0;
};

}  // namespace quatd::drivers::chips::st_lsm6dsx
