// SPDX-License-Identifier: MIT
// ST LSM6DSO / LSM6DSOX register map, datasheet names. Values: docs/driver-sources.md §1.6 — ST's
// lsm6dsox-pid lsm6dsox_reg.h (ST-DSOX ✔), the Linux st_lsm6dsx driver (LNX-LSM ✔) and Adafruit
// LSM6DS (ADA-LSM ✔).
#pragma once

#include <cstddef>
#include <cstdint>

#include "quatd/drivers/chips/st_lsm6dsx/st_lsm6dsx.hpp"

namespace quatd::drivers::chips::lsm6dsox {

// The family's common registers, bits, ODR codes and sensitivities (st_lsm6dsx.hpp).
using st_lsm6dsx::ACCEL_MG_PER_LSB;
using st_lsm6dsx::CTRL2_G_FS_125;
using st_lsm6dsx::CTRL3_C_BDU;
using st_lsm6dsx::CTRL3_C_BOOT;
using st_lsm6dsx::CTRL3_C_H_LACTIVE;
using st_lsm6dsx::CTRL3_C_IF_INC;
using st_lsm6dsx::CTRL3_C_PP_OD;
using st_lsm6dsx::CTRL3_C_SIM;
using st_lsm6dsx::CTRL3_C_SW_RESET;
using st_lsm6dsx::CTRL_FS_SHIFT;
using st_lsm6dsx::CTRL_ODR_SHIFT;
using st_lsm6dsx::GYRO_MDPS_PER_LSB;
using st_lsm6dsx::le16;
using st_lsm6dsx::ODR_HZ;
using st_lsm6dsx::RESET_WAIT_NS;

namespace reg {
inline constexpr std::uint8_t FIFO_CTRL1 = 0x07;
inline constexpr std::uint8_t FIFO_CTRL2 = 0x08;
inline constexpr std::uint8_t FIFO_CTRL3 = 0x09;  // BDR_GY [7:4], BDR_XL [3:0]
inline constexpr std::uint8_t FIFO_CTRL4 = 0x0A;  // FIFO_MODE [2:0]
inline constexpr std::uint8_t COUNTER_BDR_REG1 = 0x0B;
inline constexpr std::uint8_t INT1_CTRL = 0x0D;
using st_lsm6dsx::reg::CTRL1_XL;
using st_lsm6dsx::reg::CTRL2_G;
using st_lsm6dsx::reg::CTRL3_C;
using st_lsm6dsx::reg::WHO_AM_I;
inline constexpr std::uint8_t CTRL4_C = 0x13;
inline constexpr std::uint8_t CTRL8_XL = 0x17;  // HPCF_XL [7:5], HP_REF_MODE b4, HP_SLOPE b2
using st_lsm6dsx::reg::OUT_TEMP_L;
using st_lsm6dsx::reg::OUTX_L_A;
using st_lsm6dsx::reg::OUTX_L_G;
inline constexpr std::uint8_t FIFO_STATUS1 = 0x3A;
inline constexpr std::uint8_t FIFO_STATUS2 = 0x3B;
inline constexpr std::uint8_t FIFO_DATA_OUT_TAG = 0x78;  // then 6 data bytes 0x79..0x7E
}  // namespace reg

inline constexpr std::uint8_t WHO_AM_I_VALUE = 0x6C;

// CTRL1_XL LPF2_XL_EN b1; CTRL8_XL HPCF_XL [7:5] selects the LPF2 cut-off ODR/4 (0), /10, /20,
// /45, /100, /200, /400, /800 (7) with HP_SLOPE_XL_EN b2 clear (ST lsm6dsox-pid lsm6dsox_reg.h:
// lsm6dsox_ctrl1_xl_t, lsm6dsox_ctrl8_xl_t, lsm6dsox_hp_slope_xl_en_t LP_ODR_DIV_* ✔; code 0 =
// ODR/4 is the datasheet's CTRL8_XL table ◐).
inline constexpr std::uint8_t CTRL1_XL_LPF2_XL_EN = 1u << 1;
inline constexpr std::uint8_t CTRL8_XL_HPCF_SHIFT = 5;
inline constexpr double LPF2_XL_DIVISOR[8] = {4, 10, 20, 45, 100, 200, 400, 800};
// COUNTER_BDR_REG1: dataready_pulsed b7 (DRDY as a 75 µs pulse instead of a level)
inline constexpr std::uint8_t COUNTER_BDR_REG1_DATAREADY_PULSED = 1u << 7;
// INT1_CTRL and FIFO_CTRL4 FIFO_MODE: the family's codes
using st_lsm6dsx::FIFO_MODE_BYPASS;
using st_lsm6dsx::FIFO_MODE_CONTINUOUS;
using st_lsm6dsx::FIFO_MODE_MASK;
using st_lsm6dsx::INT1_CTRL_DRDY_G;
using st_lsm6dsx::INT1_CTRL_DRDY_XL;
// FIFO_STATUS2: DIFF_FIFO [9:8] in [1:0], OVER_RUN_LATCHED b3, FIFO_FULL_IA b5, FIFO_OVR_IA b6
inline constexpr std::uint8_t FIFO_STATUS2_DIFF_MASK = 0x03;
inline constexpr std::uint8_t FIFO_STATUS2_OVER_RUN_LATCHED = 1u << 3;
inline constexpr std::uint8_t FIFO_STATUS2_FIFO_OVR_IA = 1u << 6;

/// FIFO words: tag byte (TAG_SENSOR [7:3], TAG_CNT [2:1], TAG_PARITY b0) + 6 data bytes LE.
inline constexpr std::size_t FIFO_WORD_BYTES = 7;
inline constexpr std::uint8_t TAG_GYRO_NC = 0x01;
inline constexpr std::uint8_t TAG_ACCEL_NC = 0x02;
inline constexpr std::uint8_t TAG_TEMPERATURE = 0x03;
inline constexpr std::uint8_t TAG_TIMESTAMP = 0x04;
/// FIFO size 3 KiB (LNX-LSM ✔).
inline constexpr std::size_t FIFO_SIZE_BYTES = 3072;

/// Temperature T = raw / 256 + 25 °C (DSO/DSOX; ST-DSOX ✔).
inline constexpr double TEMP_SENSITIVITY = 256.0;
using st_lsm6dsx::TEMP_OFFSET;

}  // namespace quatd::drivers::chips::lsm6dsox
