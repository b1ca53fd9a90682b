// SPDX-License-Identifier: MIT
// InvenSense MPU-6050 / MPU-6500 / MPU-9250 register map, datasheet names (grep-able against the
// register-map PDFs). Values: docs/driver-sources.md §1.2, from the Linux inv_mpu6050 driver
// (LNX-MPU ✔) and PX4's mpu6500 / mpu9250 register headers (PX4-6500 ✔, read again for this file).
#pragma once

#include <cstddef>
#include <cstdint>

namespace quatd::drivers::chips::mpu6xxx {

namespace reg {
inline constexpr std::uint8_t SMPLRT_DIV = 0x19;
inline constexpr std::uint8_t CONFIG = 0x1A;
inline constexpr std::uint8_t GYRO_CONFIG = 0x1B;
inline constexpr std::uint8_t ACCEL_CONFIG = 0x1C;
inline constexpr std::uint8_t ACCEL_CONFIG2 = 0x1D;  // MPU-6500 family only
inline constexpr std::uint8_t FIFO_EN = 0x23;
inline constexpr std::uint8_t I2C_MST_CTRL = 0x24;
inline constexpr std::uint8_t INT_PIN_CFG = 0x37;
inline constexpr std::uint8_t INT_ENABLE = 0x38;
inline constexpr std::uint8_t INT_STATUS = 0x3A;
inline constexpr std::uint8_t ACCEL_XOUT_H = 0x3B;  // ..0x40, then TEMP_OUT, GYRO_XOUT
inline constexpr std::uint8_t TEMP_OUT_H = 0x41;
inline constexpr std::uint8_t GYRO_XOUT_H = 0x43;
inline constexpr std::uint8_t SIGNAL_PATH_RESET = 0x68;
inline constexpr std::uint8_t USER_CTRL = 0x6A;
inline constexpr std::uint8_t PWR_MGMT_1 = 0x6B;
inline constexpr std::uint8_t PWR_MGMT_2 = 0x6C;
inline constexpr std::uint8_t FIFO_COUNTH = 0x72;
inline constexpr std::uint8_t FIFO_COUNTL = 0x73;
inline constexpr std::uint8_t FIFO_R_W = 0x74;
inline constexpr std::uint8_t WHO_AM_I = 0x75;
}  // namespace reg

// CONFIG
inline constexpr std::uint8_t CONFIG_FIFO_MODE = 1u << 6;  // 6500 family: stop when full
inline constexpr std::uint8_t CONFIG_DLPF_CFG_MASK = 0x07;
// GYRO_CONFIG / ACCEL_CONFIG: full scale in bits [4:3]; FCHOICE_B [1:0] (6500)
inline constexpr std::uint8_t GYRO_CONFIG_FS_SEL_SHIFT = 3;
inline constexpr std::uint8_t GYRO_CONFIG_FS_SEL_MASK = 0x18;
inline constexpr std::uint8_t GYRO_CONFIG_FCHOICE_B_MASK = 0x03;
inline constexpr std::uint8_t ACCEL_CONFIG_AFS_SEL_SHIFT = 3;
inline constexpr std::uint8_t ACCEL_CONFIG_AFS_SEL_MASK = 0x18;
// ACCEL_CONFIG2 (6500): ACCEL_FCHOICE_B bit3, A_DLPF_CFG [2:0]
inline constexpr std::uint8_t ACCEL_CONFIG2_FCHOICE_B = 1u << 3;
inline constexpr std::uint8_t ACCEL_CONFIG2_A_DLPF_CFG_MASK = 0x07;
// FIFO_EN
inline constexpr std::uint8_t FIFO_EN_TEMP_OUT = 1u << 7;
inline constexpr std::uint8_t FIFO_EN_XG = 1u << 6;
inline constexpr std::uint8_t FIFO_EN_YG = 1u << 5;
inline constexpr std::uint8_t FIFO_EN_ZG = 1u << 4;
inline constexpr std::uint8_t FIFO_EN_ACCEL = 1u << 3;
inline constexpr std::uint8_t FIFO_EN_SLV_MASK = 0x07;
// INT_PIN_CFG
inline constexpr std::uint8_t INT_PIN_CFG_ACTL = 1u << 7;  // 1 = active low
inline constexpr std::uint8_t INT_PIN_CFG_OPEN = 1u << 6;  // 1 = open drain
inline constexpr std::uint8_t INT_PIN_CFG_LATCH_INT_EN = 1u << 5;
inline constexpr std::uint8_t INT_PIN_CFG_INT_ANYRD_2CLEAR = 1u << 4;
inline constexpr std::uint8_t INT_PIN_CFG_BYPASS_EN = 1u << 1;
// INT_ENABLE / INT_STATUS
inline constexpr std::uint8_t INT_ENABLE_FIFO_OFLOW_EN = 1u << 4;
inline constexpr std::uint8_t INT_ENABLE_DATA_RDY_EN = 1u << 0;
inline constexpr std::uint8_t INT_STATUS_FIFO_OFLOW_INT = 1u << 4;
inline constexpr std::uint8_t INT_STATUS_DATA_RDY_INT = 1u << 0;
// USER_CTRL
inline constexpr std::uint8_t USER_CTRL_FIFO_EN = 1u << 6;
inline constexpr std::uint8_t USER_CTRL_I2C_MST_EN = 1u << 5;
inline constexpr std::uint8_t USER_CTRL_I2C_IF_DIS = 1u << 4;  // SPI only: never on I2C
inline constexpr std::uint8_t USER_CTRL_FIFO_RST = 1u << 2;
inline constexpr std::uint8_t USER_CTRL_I2C_MST_RST = 1u << 1;
inline constexpr std::uint8_t USER_CTRL_SIG_COND_RST = 1u << 0;
// PWR_MGMT_1
inline constexpr std::uint8_t PWR_MGMT_1_H_RESET = 1u << 7;
inline constexpr std::uint8_t PWR_MGMT_1_SLEEP = 1u << 6;
inline constexpr std::uint8_t PWR_MGMT_1_CYCLE = 1u << 5;
inline constexpr std::uint8_t PWR_MGMT_1_TEMP_DIS = 1u << 3;
inline constexpr std::uint8_t PWR_MGMT_1_CLKSEL_MASK = 0x07;
inline constexpr std::uint8_t PWR_MGMT_1_CLKSEL_PLL = 0x01;  // gyro PLL / auto
// PWR_MGMT_2: accel standby [5:3], gyro standby [2:0]
inline constexpr std::uint8_t PWR_MGMT_2_STBY_MASK = 0x3F;

/// WHO_AM_I values (LNX-MPU ✔).
inline constexpr std::uint8_t WHO_AM_I_MPU6050 = 0x68;
inline constexpr std::uint8_t WHO_AM_I_MPU6500 = 0x70;
inline constexpr std::uint8_t WHO_AM_I_MPU9250 = 0x71;
inline constexpr std::uint8_t WHO_AM_I_MPU9255 = 0x73;

/// FIFO sizes, bytes: 6050 1024, 6500/9250/9255 512 (LNX-MPU hw_info ✔; PX4-6500 SIZE = 512 ✔).
inline constexpr std::size_t FIFO_SIZE_MPU6050 = 1024;
inline constexpr std::size_t FIFO_SIZE_MPU6500 = 512;
/// FIFO frame with FIFO_EN = ACCEL | TEMP_OUT | XG | YG | ZG, in register order: accel (6),
/// temp (2), gyro (6), all s16 big-endian (LNX-MPU scan order ✔).
inline constexpr std::size_t FIFO_FRAME_BYTES = 14;

/// Internal sample rate with the DLPF on (DLPF_CFG 1..6): 1 kHz (LNX-MPU ✔).
inline constexpr double INTERNAL_RATE_DLPF_HZ = 1000.0;
/// Reset: wait 100 ms after H_RESET (LNX-MPU, PX4-6500 ✔).
inline constexpr std::int64_t RESET_WAIT_NS = 100'000'000;

/// Temperature: 6050 T = raw/340 + 36.53; 6500/9250 T = raw/333.87 + 21 (LNX-MPU, PX4-6500 ✔).
inline constexpr double TEMP_SENSITIVITY_MPU6050 = 340.0;
inline constexpr double TEMP_OFFSET_MPU6050 = 36.53;
inline constexpr double TEMP_SENSITIVITY_MPU6500 = 333.87;
inline constexpr double TEMP_OFFSET_MPU6500 = 21.0;

}  // namespace quatd::drivers::chips::mpu6xxx
