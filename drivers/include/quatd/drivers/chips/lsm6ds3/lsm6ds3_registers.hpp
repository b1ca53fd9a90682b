// SPDX-License-Identifier: MIT
// ST LSM6DS3 / LSM6DSL register map, datasheet names. Values: docs/driver-sources.md §1.6 and,
// re-read for this driver, ST's lsm6ds3-pid lsm6ds3_reg.h (ST-DS3 ✔: addresses, bit fields, FIFO
// modes, decimation and FIFO ODR codes, FIFO_STATUS1..4 layout, T = raw/16 + 25) and the Linux
// st_lsm6dsx settings table and FIFO reader (LNX-LSM ✔: WHO_AM_I 0x69 / 0x6A, FIFO sizes 1365 /
// 682 six-byte data sets, DIFF_FIFO 12 / 11 bits, decimator FIFO_CTRL3, threshold in 2-byte words).
#pragma once

#include <cstddef>
#include <cstdint>

#include "quatd/drivers/chips/st_lsm6dsx/st_lsm6dsx.hpp"

namespace quatd::drivers::chips::lsm6ds3 {

namespace reg {
inline constexpr std::uint8_t FIFO_CTRL1 = 0x06;  // FTH [7:0] (threshold, 16-bit words)
inline constexpr std::uint8_t FIFO_CTRL2 = 0x07;  // FTH [11:8] in [3:0]; TIMER_PEDO_FIFO_EN b7
inline constexpr std::uint8_t FIFO_CTRL3 = 0x08;  // DEC_FIFO_GYRO [5:3], DEC_FIFO_XL [2:0]
inline constexpr std::uint8_t FIFO_CTRL4 = 0x09;  // DEC_DS4 [5:3], DEC_DS3 [2:0], ONLY_HIGH_DATA b6
inline constexpr std::uint8_t FIFO_CTRL5 = 0x0A;  // ODR_FIFO [6:3], FIFO_MODE [2:0]
inline constexpr std::uint8_t INT1_CTRL = 0x0D;
using st_lsm6dsx::reg::CTRL1_XL;
using st_lsm6dsx::reg::CTRL2_G;
using st_lsm6dsx::reg::CTRL3_C;
using st_lsm6dsx::reg::OUT_TEMP_L;
using st_lsm6dsx::reg::OUTX_L_A;
using st_lsm6dsx::reg::OUTX_L_G;
using st_lsm6dsx::reg::WHO_AM_I;
inline constexpr std::uint8_t CTRL4_C = 0x13;
inline constexpr std::uint8_t CTRL8_XL = 0x17;  // LPF2_XL_EN b7, HPCF_XL [6:5], HP_SLOPE_XL_EN b2
inline constexpr std::uint8_t FIFO_STATUS1 = 0x3A;     // DIFF_FIFO [7:0] (unread 16-bit words)
inline constexpr std::uint8_t FIFO_STATUS2 = 0x3B;     // FTH b7, OVER_RUN b6, FULL b5, EMPTY b4
inline constexpr std::uint8_t FIFO_STATUS3 = 0x3C;     // FIFO_PATTERN [7:0]
inline constexpr std::uint8_t FIFO_STATUS4 = 0x3D;     // FIFO_PATTERN [9:8] in [1:0]
inline constexpr std::uint8_t FIFO_DATA_OUT_L = 0x3E;  // then _H; the kernel reads whole
                                                       // patterns in one block from here
}  // namespace reg

// CTRL8_XL: LPF2_XL_EN b7 and HPCF_XL [6:5] with LPF2 cut-offs ODR/50 (0), /100 (1), /9 (2),
// /400 (3); HP_SLOPE_XL_EN b2 and (DSL) INPUT_COMPOSITE b3 clear = low-pass path, low latency
// (ST lsm6ds3-pid lsm6ds3_reg.h lsm6ds3_ctrl8_xl_t / lsm6ds3_lp_bw_t, lsm6dsl-pid lsm6dsl_reg.h
// lsm6dsl_ctrl8_xl_t / lsm6dsl_input_composite_t LOW_LAT_LP_ODR_DIV_* ✔).
inline constexpr std::uint8_t CTRL8_XL_LPF2_XL_EN = 1u << 7;
inline constexpr std::uint8_t CTRL8_XL_HPCF_SHIFT = 5;
/// LPF2 choices from the widest: {HPCF_XL code, ODR divisor}.
struct Lpf2Choice {
  std::uint8_t code;
  double divisor;
};
inline constexpr Lpf2Choice LPF2_XL_CHOICES[4] = {{2, 9}, {0, 50}, {1, 100}, {3, 400}};
using st_lsm6dsx::CTRL3_C_BDU;
using st_lsm6dsx::CTRL3_C_BLE;
using st_lsm6dsx::CTRL3_C_BOOT;
using st_lsm6dsx::CTRL3_C_H_LACTIVE;
using st_lsm6dsx::CTRL3_C_IF_INC;
using st_lsm6dsx::CTRL3_C_PP_OD;
using st_lsm6dsx::CTRL3_C_SIM;
using st_lsm6dsx::CTRL3_C_SW_RESET;

inline constexpr std::uint8_t WHO_AM_I_LSM6DS3 = 0x69;  // also LSM6DS3H (4 KiB FIFO)
inline constexpr std::uint8_t WHO_AM_I_LSM6DSL = 0x6A;  // also LSM6DSM, ISM330DLC, LSM6DS3TR-C

// INT1_CTRL: INT1_DRDY_XL b0, INT1_DRDY_G b1, INT1_BOOT b2, INT1_FTH b3, INT1_FIFO_OVR b4,
// INT1_FULL_FLAG b5 (ST-DS3 ✔; the kernel routes INT1_FTH, LNX-LSM irq1 = 0x0D bit 3).
using st_lsm6dsx::INT1_CTRL_DRDY_G;
inline constexpr std::uint8_t INT1_CTRL_FTH = 1u << 3;
// FIFO_CTRL2
inline constexpr std::uint8_t FIFO_CTRL2_FTH_MASK = 0x0F;
inline constexpr std::uint8_t FIFO_CTRL2_TIMER_PEDO_FIFO_EN = 1u << 7;
// FIFO_CTRL3 decimation codes: 0 = not in FIFO, 1 = every sample, 2..7 = /2, /3, /4, /8, /16, /32
inline constexpr std::uint8_t FIFO_CTRL3_DEC_GYRO_SHIFT = 3;
inline constexpr std::uint8_t FIFO_DEC_NONE = 1;
// FIFO_CTRL5
inline constexpr std::uint8_t FIFO_CTRL5_ODR_SHIFT = 3;  // same codes as ODR_XL, up to 10
using st_lsm6dsx::FIFO_MODE_BYPASS;
using st_lsm6dsx::FIFO_MODE_CONTINUOUS;
using st_lsm6dsx::FIFO_MODE_MASK;
// FIFO_STATUS2
inline constexpr std::uint8_t FIFO_STATUS2_FTH = 1u << 7;
inline constexpr std::uint8_t FIFO_STATUS2_OVER_RUN = 1u << 6;
inline constexpr std::uint8_t FIFO_STATUS2_FIFO_FULL = 1u << 5;
inline constexpr std::uint8_t FIFO_STATUS2_FIFO_EMPTY = 1u << 4;
inline constexpr std::uint8_t FIFO_STATUS4_PATTERN_MASK = 0x03;

/// The FIFO holds untagged 16-bit words; with gyro and accel both undecimated the pattern is
/// six words: gyro x, y, z, then accel x, y, z (LNX-LSM buffer comment: "1st data set is reserved
/// for gyroscope data, 2nd for accelerometer"). FIFO_PATTERN is the index of the next word.
inline constexpr std::size_t FIFO_WORD_BYTES = 2;
inline constexpr std::size_t PATTERN_WORDS = 6;

/// Per-part differences (LNX-LSM settings ✔; DSL temperature ST-DSOX family / ADA-LSM ✔).
struct Variant {
  const char* part;
  std::uint8_t who_am_i;
  std::size_t fifo_words;       ///< capacity in 16-bit words
  std::uint8_t diff_high_mask;  ///< DIFF_FIFO high bits in FIFO_STATUS2
  double temp_lsb_per_c;        ///< T = raw / this + 25 °C
  std::uint8_t max_odr_code;    ///< highest gyro ODR code offered
};
/// LSM6DS3: 8 KiB FIFO (1365 data sets = 4095 words), DIFF_FIFO [11:0], T = raw/16 + 25; gyro
/// ODR up to 1.66 kHz (ST-DS3 lsm6ds3_odr_g_t stops at 1k66Hz).
inline constexpr Variant LSM6DS3{"LSM6DS3", WHO_AM_I_LSM6DS3, 4095, 0x0F, 16.0, 8};
/// LSM6DSL: 4 KiB FIFO (682 data sets = 4092 bytes = 2046 words), DIFF_FIFO [10:0],
/// T = raw/256 + 25. Rates are offered up to 1.66 kHz like the DS3 (higher ones not checked).
inline constexpr Variant LSM6DSL{"LSM6DSL", WHO_AM_I_LSM6DSL, 2046, 0x07, 256.0, 8};

using st_lsm6dsx::TEMP_OFFSET;

}  // namespace quatd::drivers::chips::lsm6ds3
