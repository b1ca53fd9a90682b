// SPDX-License-Identifier: MIT
// Bosch BMI160 register map, datasheet names. Values: docs/driver-sources.md §1.7 — the Linux
// bmi160 driver (LNX-BMI160 ✔; its ODR and scale tables re-read for this file), Bosch
// BMI160_SensorAPI bmi160_defs.h (BS-160 ✔) and ArduPilot's AP_InertialSensor_BMI160 (AP-160 ✔).
#pragma once

#include <cstddef>
#include <cstdint>

namespace quatd::drivers::chips::bmi160 {

namespace reg {
inline constexpr std::uint8_t CHIP_ID = 0x00;
inline constexpr std::uint8_t ERR_REG = 0x02;
inline constexpr std::uint8_t PMU_STATUS = 0x03;
inline constexpr std::uint8_t DATA_GYR_X_L = 0x0C;  // gyro 0x0C..0x11, accel 0x12..0x17, LE
inline constexpr std::uint8_t DATA_ACC_X_L = 0x12;
inline constexpr std::uint8_t STATUS = 0x1B;
inline constexpr std::uint8_t TEMPERATURE_0 = 0x20;  // s16 LE
inline constexpr std::uint8_t FIFO_LENGTH_0 = 0x22;  // 11-bit byte count, LE
inline constexpr std::uint8_t FIFO_DATA = 0x24;
inline constexpr std::uint8_t ACC_CONF = 0x40;
inline constexpr std::uint8_t ACC_RANGE = 0x41;
inline constexpr std::uint8_t GYR_CONF = 0x42;
inline constexpr std::uint8_t GYR_RANGE = 0x43;
inline constexpr std::uint8_t FIFO_CONFIG_0 = 0x46;
inline constexpr std::uint8_t FIFO_CONFIG_1 = 0x47;
inline constexpr std::uint8_t INT_EN_1 = 0x51;
inline constexpr std::uint8_t INT_OUT_CTRL = 0x53;
inline constexpr std::uint8_t INT_LATCH = 0x54;
inline constexpr std::uint8_t INT_MAP_1 = 0x56;
inline constexpr std::uint8_t CMD = 0x7E;
}  // namespace reg

inline constexpr std::uint8_t CHIP_ID_VALUE = 0xD1;

// CMD values (LNX-BMI160, AP-160 ✔)
inline constexpr std::uint8_t CMD_SOFTRESET = 0xB6;
inline constexpr std::uint8_t CMD_FIFO_FLUSH = 0xB0;
inline constexpr std::uint8_t CMD_ACC_NORMAL = 0x11;
inline constexpr std::uint8_t CMD_GYR_NORMAL = 0x15;

// PMU_STATUS: acc [5:4], gyr [3:2], 0b01 = normal (datasheet as remembered ◐)
inline constexpr std::uint8_t PMU_STATUS_ACC_MASK = 0x30;
inline constexpr std::uint8_t PMU_STATUS_ACC_NORMAL = 0x10;
inline constexpr std::uint8_t PMU_STATUS_GYR_MASK = 0x0C;
inline constexpr std::uint8_t PMU_STATUS_GYR_NORMAL = 0x04;

// ACC_CONF / GYR_CONF: ODR [3:0], BWP [6:4] (ACC) / [5:4] (GYR), 0b010 = normal filter
inline constexpr std::uint8_t CONF_ODR_MASK = 0x0F;
inline constexpr std::uint8_t ACC_CONF_BWP_NORMAL = 0x20;
inline constexpr std::uint8_t ACC_CONF_BWP_MASK = 0x70;
inline constexpr std::uint8_t ACC_CONF_BWP_SHIFT = 4;
inline constexpr std::uint8_t GYR_CONF_BWP_SHIFT = 4;
inline constexpr std::uint8_t ACC_CONF_US = 0x80;  // undersampling (low power): off
inline constexpr std::uint8_t GYR_CONF_BWP_NORMAL = 0x20;
inline constexpr std::uint8_t GYR_CONF_BWP_MASK = 0x30;

// FIFO_CONFIG_1
inline constexpr std::uint8_t FIFO_CONFIG_1_GYR_EN = 1u << 7;
inline constexpr std::uint8_t FIFO_CONFIG_1_ACC_EN = 1u << 6;
inline constexpr std::uint8_t FIFO_CONFIG_1_MAG_EN = 1u << 5;
inline constexpr std::uint8_t FIFO_CONFIG_1_HEADER_EN = 1u << 4;
inline constexpr std::uint8_t FIFO_CONFIG_1_TAG_INT1_EN = 1u << 3;
inline constexpr std::uint8_t FIFO_CONFIG_1_TAG_INT2_EN = 1u << 2;
inline constexpr std::uint8_t FIFO_CONFIG_1_TIME_EN = 1u << 1;

// Interrupts (LNX-BMI160, AP-160, BS-160 ✔)
inline constexpr std::uint8_t INT_EN_1_DRDY_EN = 1u << 4;
inline constexpr std::uint8_t INT_OUT_CTRL_INT1_EDGE = 1u << 0;
inline constexpr std::uint8_t INT_OUT_CTRL_INT1_LVL = 1u << 1;  // 1 = active high
inline constexpr std::uint8_t INT_OUT_CTRL_INT1_OD = 1u << 2;
inline constexpr std::uint8_t INT_OUT_CTRL_INT1_OUTPUT_EN = 1u << 3;
inline constexpr std::uint8_t INT_LATCH_MODE_MASK = 0x0F;  // 0 = non-latched
inline constexpr std::uint8_t INT_MAP_1_INT1_DRDY = 1u << 7;

/// Headerless FIFO frame with gyro and accel enabled: gyro xyz then accel xyz, s16 LE (BS-160,
/// AP-160 ✔).
inline constexpr std::size_t FIFO_FRAME_BYTES = 12;
/// FIFO size 1024 bytes (◐ docs/driver-sources.md §1.7).
inline constexpr std::size_t FIFO_SIZE = 1024;

/// ODR code for a rate: 100 Hz · 2^(code − 8); accel 0x05..0x0C (12.5..1600 Hz), gyro
/// 0x06..0x0D (25..3200 Hz) (LNX-BMI160 ✔). Both run at the same rate here: 25..1600 Hz.
inline constexpr std::uint8_t ODR_CODE_MIN = 0x06;
inline constexpr std::uint8_t ODR_CODE_MAX = 0x0C;

/// Temperature T = raw / 512 + 23 °C (◐: confirmed for the BMI270, assumed for the BMI160).
inline constexpr double TEMP_SENSITIVITY = 512.0;
inline constexpr double TEMP_OFFSET = 23.0;

/// Soft reset: ≥ 1 ms (LNX-BMI160, BS-160 ✔); accel normal ≥ 3.8 ms, gyro normal ≥ 80 ms
/// (LNX-BMI160, AP-160 ✔).
inline constexpr std::int64_t RESET_WAIT_NS = 2'000'000;

}  // namespace quatd::drivers::chips::bmi160
