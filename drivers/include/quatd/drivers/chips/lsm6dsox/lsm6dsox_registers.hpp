// SPDX-License-Identifier: MIT
// ST LSM6DSO / LSM6DSOX register map, datasheet names. Values: drivers.md §1.6 — ST's
// lsm6dsox-pid lsm6dsox_reg.h (ST-DSOX ✔), the Linux st_lsm6dsx driver (K-LSM ✔) and Adafruit
// LSM6DS (ADA-LSM ✔).
#pragma once

#include <cstddef>
#include <cstdint>

namespace quatd::drivers::chips::lsm6dsox {

namespace reg {
inline constexpr std::uint8_t FIFO_CTRL1 = 0x07;
inline constexpr std::uint8_t FIFO_CTRL2 = 0x08;
inline constexpr std::uint8_t FIFO_CTRL3 = 0x09;  // BDR_GY [7:4], BDR_XL [3:0]
inline constexpr std::uint8_t FIFO_CTRL4 = 0x0A;  // FIFO_MODE [2:0]
inline constexpr std::uint8_t COUNTER_BDR_REG1 = 0x0B;
inline constexpr std::uint8_t INT1_CTRL = 0x0D;
inline constexpr std::uint8_t WHO_AM_I = 0x0F;
inline constexpr std::uint8_t CTRL1_XL = 0x10;
inline constexpr std::uint8_t CTRL2_G = 0x11;
inline constexpr std::uint8_t CTRL3_C = 0x12;
inline constexpr std::uint8_t CTRL4_C = 0x13;
inline constexpr std::uint8_t OUT_TEMP_L = 0x20;  // s16 LE
inline constexpr std::uint8_t OUTX_L_G = 0x22;
inline constexpr std::uint8_t OUTX_L_A = 0x28;
inline constexpr std::uint8_t FIFO_STATUS1 = 0x3A;
inline constexpr std::uint8_t FIFO_STATUS2 = 0x3B;
inline constexpr std::uint8_t FIFO_DATA_OUT_TAG = 0x78;  // then 6 data bytes 0x79..0x7E
}  // namespace reg

inline constexpr std::uint8_t WHO_AM_I_VALUE = 0x6C;

// CTRL3_C
inline constexpr std::uint8_t CTRL3_C_BOOT = 1u << 7;
inline constexpr std::uint8_t CTRL3_C_BDU = 1u << 6;
inline constexpr std::uint8_t CTRL3_C_H_LACTIVE = 1u << 5;  // 1 = INT active low
inline constexpr std::uint8_t CTRL3_C_PP_OD = 1u << 4;      // 1 = open drain
inline constexpr std::uint8_t CTRL3_C_SIM = 1u << 3;
inline constexpr std::uint8_t CTRL3_C_IF_INC = 1u << 2;
inline constexpr std::uint8_t CTRL3_C_SW_RESET = 1u << 0;
// CTRL1_XL / CTRL2_G: ODR [7:4], FS [3:2]; CTRL2_G FS_125 b1; CTRL1_XL LPF2_XL_EN b1
inline constexpr std::uint8_t CTRL_ODR_SHIFT = 4;
inline constexpr std::uint8_t CTRL_FS_SHIFT = 2;
inline constexpr std::uint8_t CTRL2_G_FS_125 = 1u << 1;
inline constexpr std::uint8_t CTRL1_XL_LPF2_XL_EN = 1u << 1;
// COUNTER_BDR_REG1: dataready_pulsed b7 (DRDY as a 75 µs pulse instead of a level)
inline constexpr std::uint8_t COUNTER_BDR_REG1_DATAREADY_PULSED = 1u << 7;
// INT1_CTRL
inline constexpr std::uint8_t INT1_CTRL_DRDY_XL = 1u << 0;
inline constexpr std::uint8_t INT1_CTRL_DRDY_G = 1u << 1;
// FIFO_CTRL4 FIFO_MODE
inline constexpr std::uint8_t FIFO_MODE_MASK = 0x07;
inline constexpr std::uint8_t FIFO_MODE_BYPASS = 0x00;
inline constexpr std::uint8_t FIFO_MODE_CONTINUOUS = 0x06;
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
/// FIFO size 3 KiB (K-LSM ✔).
inline constexpr std::size_t FIFO_SIZE_BYTES = 3072;

/// ODR codes 1..10 of CTRL1_XL / CTRL2_G / FIFO_CTRL3 (K-LSM, ST-DSOX ✔).
inline constexpr double ODR_HZ[11] = {0, 12.5, 26, 52, 104, 208, 416, 833, 1666, 3332, 6667};

/// Sensitivities (ST-DSOX, K-LSM ✔): accel mg/LSB by FS code 0..3 (±2, ±16, ±4, ±8 g); gyro
/// mdps/LSB for ±125, 250, 500, 1000, 2000 dps. Not full scale / 32768: ±2000 dps is 70 mdps.
inline constexpr double ACCEL_MG_PER_LSB[4] = {0.061, 0.488, 0.122, 0.244};
inline constexpr double GYRO_MDPS_PER_LSB[5] = {4.375, 8.75, 17.5, 35.0, 70.0};

/// Temperature T = raw / 256 + 25 °C (DSO/DSOX; ST-DSOX ✔).
inline constexpr double TEMP_SENSITIVITY = 256.0;
inline constexpr double TEMP_OFFSET = 25.0;

/// After SW_RESET the kernel waits 50 ms (K-LSM ✔).
inline constexpr std::int64_t RESET_WAIT_NS = 50'000'000;

}  // namespace quatd::drivers::chips::lsm6dsox
