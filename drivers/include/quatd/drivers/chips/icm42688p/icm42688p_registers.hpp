// SPDX-License-Identifier: MIT
// TDK ICM-42688-P register map (bank 0), datasheet names. Values: docs/driver-sources.md §1.5 — the
// Linux inv_icm42600 driver (LNX-ICM426 ✔) and PX4's InvenSense_ICM42688P_registers.hpp (PX4-42688
// ✔, read again for this file: register addresses, FIFO header bits, STOP-on-FULL = 0b11).
#pragma once

#include <cstddef>
#include <cstdint>

namespace quatd::drivers::chips::icm42688p {

namespace reg {
inline constexpr std::uint8_t DEVICE_CONFIG = 0x11;
inline constexpr std::uint8_t INT_CONFIG = 0x14;
inline constexpr std::uint8_t FIFO_CONFIG = 0x16;
inline constexpr std::uint8_t TEMP_DATA1 = 0x1D;
inline constexpr std::uint8_t ACCEL_DATA_X1 = 0x1F;
inline constexpr std::uint8_t GYRO_DATA_X1 = 0x25;
inline constexpr std::uint8_t INT_STATUS = 0x2D;
inline constexpr std::uint8_t FIFO_COUNTH = 0x2E;
inline constexpr std::uint8_t FIFO_COUNTL = 0x2F;
inline constexpr std::uint8_t FIFO_DATA = 0x30;
inline constexpr std::uint8_t SIGNAL_PATH_RESET = 0x4B;
inline constexpr std::uint8_t INTF_CONFIG0 = 0x4C;
inline constexpr std::uint8_t INTF_CONFIG1 = 0x4D;
inline constexpr std::uint8_t PWR_MGMT0 = 0x4E;
inline constexpr std::uint8_t GYRO_CONFIG0 = 0x4F;
inline constexpr std::uint8_t ACCEL_CONFIG0 = 0x50;
inline constexpr std::uint8_t GYRO_CONFIG1 = 0x51;
inline constexpr std::uint8_t GYRO_ACCEL_CONFIG0 = 0x52;
inline constexpr std::uint8_t ACCEL_CONFIG1 = 0x53;
inline constexpr std::uint8_t TMST_CONFIG = 0x54;
inline constexpr std::uint8_t FIFO_CONFIG1 = 0x5F;
inline constexpr std::uint8_t FIFO_CONFIG2 = 0x60;
inline constexpr std::uint8_t FIFO_CONFIG3 = 0x61;
inline constexpr std::uint8_t INT_CONFIG0 = 0x63;
inline constexpr std::uint8_t INT_CONFIG1 = 0x64;
inline constexpr std::uint8_t INT_SOURCE0 = 0x65;
inline constexpr std::uint8_t WHO_AM_I = 0x75;
inline constexpr std::uint8_t REG_BANK_SEL = 0x76;
}  // namespace reg

inline constexpr std::uint8_t WHO_AM_I_VALUE = 0x47;

// DEVICE_CONFIG
inline constexpr std::uint8_t DEVICE_CONFIG_SOFT_RESET_CONFIG = 1u << 0;
// INT_CONFIG (INT1): mode b2 (1 = latched), drive b1 (1 = push-pull), polarity b0 (1 = high)
inline constexpr std::uint8_t INT_CONFIG_INT1_MODE = 1u << 2;
inline constexpr std::uint8_t INT_CONFIG_INT1_DRIVE_CIRCUIT = 1u << 1;
inline constexpr std::uint8_t INT_CONFIG_INT1_POLARITY = 1u << 0;
// FIFO_CONFIG [7:6]: 0 bypass, 1 stream, 3 stop-on-full
inline constexpr std::uint8_t FIFO_CONFIG_MODE_MASK = 0xC0;
inline constexpr std::uint8_t FIFO_CONFIG_MODE_STREAM = 0x40;
inline constexpr std::uint8_t FIFO_CONFIG_MODE_STOP_ON_FULL = 0xC0;
// INT_STATUS (clear on read)
inline constexpr std::uint8_t INT_STATUS_RESET_DONE_INT = 1u << 4;
inline constexpr std::uint8_t INT_STATUS_DATA_RDY_INT = 1u << 3;
inline constexpr std::uint8_t INT_STATUS_FIFO_THS_INT = 1u << 2;
inline constexpr std::uint8_t INT_STATUS_FIFO_FULL_INT = 1u << 1;
// SIGNAL_PATH_RESET
inline constexpr std::uint8_t SIGNAL_PATH_RESET_FIFO_FLUSH = 1u << 1;
// INTF_CONFIG0: FIFO count in records b6, count big-endian b5, data big-endian b4
inline constexpr std::uint8_t INTF_CONFIG0_FIFO_COUNT_REC = 1u << 6;
inline constexpr std::uint8_t INTF_CONFIG0_FIFO_COUNT_ENDIAN = 1u << 5;
inline constexpr std::uint8_t INTF_CONFIG0_SENSOR_DATA_ENDIAN = 1u << 4;
// PWR_MGMT0
inline constexpr std::uint8_t PWR_MGMT0_TEMP_DIS = 1u << 5;
inline constexpr std::uint8_t PWR_MGMT0_IDLE = 1u << 4;
inline constexpr std::uint8_t PWR_MGMT0_GYRO_MODE_LOW_NOISE = 0x0C;
inline constexpr std::uint8_t PWR_MGMT0_ACCEL_MODE_LOW_NOISE = 0x03;
// GYRO_CONFIG0 / ACCEL_CONFIG0: FS_SEL [7:5], ODR [3:0]
inline constexpr std::uint8_t CONFIG0_FS_SEL_SHIFT = 5;
inline constexpr std::uint8_t CONFIG0_FS_SEL_MASK = 0xE0;
inline constexpr std::uint8_t CONFIG0_ODR_MASK = 0x0F;
// FIFO_CONFIG1
inline constexpr std::uint8_t FIFO_CONFIG1_RESUME_PARTIAL_RD = 1u << 6;
inline constexpr std::uint8_t FIFO_CONFIG1_WM_GT_TH = 1u << 5;
inline constexpr std::uint8_t FIFO_CONFIG1_HIRES_EN = 1u << 4;
inline constexpr std::uint8_t FIFO_CONFIG1_TMST_FSYNC_EN = 1u << 3;
inline constexpr std::uint8_t FIFO_CONFIG1_TEMP_EN = 1u << 2;
inline constexpr std::uint8_t FIFO_CONFIG1_GYRO_EN = 1u << 1;
inline constexpr std::uint8_t FIFO_CONFIG1_ACCEL_EN = 1u << 0;
// INT_CONFIG1: INT_ASYNC_RESET b4 must be cleared for correct INT operation (PX4, LNX-ICM426 ✔)
inline constexpr std::uint8_t INT_CONFIG1_INT_TPULSE_DURATION = 1u << 6;
inline constexpr std::uint8_t INT_CONFIG1_INT_TDEASSERT_DISABLE = 1u << 5;
inline constexpr std::uint8_t INT_CONFIG1_INT_ASYNC_RESET = 1u << 4;
// INT_SOURCE0
inline constexpr std::uint8_t INT_SOURCE0_RESET_DONE_INT1_EN = 1u << 4;
inline constexpr std::uint8_t INT_SOURCE0_UI_DRDY_INT1_EN = 1u << 3;
inline constexpr std::uint8_t INT_SOURCE0_FIFO_THS_INT1_EN = 1u << 2;
inline constexpr std::uint8_t INT_SOURCE0_FIFO_FULL_INT1_EN = 1u << 1;

// FIFO packet 3 (accel + gyro): header, accel xyz (6), gyro xyz (6), temperature s8, timestamp
// u16; all big-endian (LNX-ICM426 buffer, PX4-42688 ✔). Header 0b0110_10xx: ACCEL b6, GYRO b5,
// TIMESTAMP_FSYNC [3:2] = 10 (ODR timestamp); MSG b7 = FIFO empty.
inline constexpr std::size_t FIFO_PACKET3_BYTES = 16;
inline constexpr std::uint8_t FIFO_HEADER_MSG = 1u << 7;
inline constexpr std::uint8_t FIFO_HEADER_ACCEL = 1u << 6;
inline constexpr std::uint8_t FIFO_HEADER_GYRO = 1u << 5;
inline constexpr std::uint8_t FIFO_HEADER_20 = 1u << 4;
inline constexpr std::uint8_t FIFO_HEADER_TIMESTAMP_ODR = 0x08;
inline constexpr std::size_t FIFO_SIZE = 2048;

/// ODR codes of GYRO_CONFIG0 / ACCEL_CONFIG0 [3:0] (LNX-ICM426 ✔ for 3..15, PX4-42688 ✔ for 1, 2).
struct OdrCode {
  double rate_hz;
  std::uint8_t code;
};
inline constexpr OdrCode ODR_CODES[] = {{32000, 1}, {16000, 2}, {8000, 3}, {4000, 4},
                                        {2000, 5},  {1000, 6},  {500, 15}, {200, 7},
                                        {100, 8},   {50, 9},    {25, 10},  {12.5, 11}};

/// Register temperature T = raw / 132.48 + 25 °C (LNX-ICM426, PX4-42688 ✔); FIFO s8 temperature
/// T = raw / 2.07 + 25 °C (◐ docs/driver-sources.md §6 open item).
inline constexpr double TEMP_SENSITIVITY = 132.48;
inline constexpr double FIFO_TEMP_SENSITIVITY = 2.07;
inline constexpr double TEMP_OFFSET = 25.0;

/// Soft reset: wait 1 ms, then RESET_DONE in INT_STATUS (LNX-ICM426, PX4-42688 ✔).
inline constexpr std::int64_t RESET_WAIT_NS = 1'000'000;
/// After turning sensors on, no register writes for 200 µs; gyro needs ~30-60 ms to settle
/// (PX4 waits 30 ms, kernel 60 ms ✔).
inline constexpr std::int64_t SENSOR_START_NS = 60'000'000;

}  // namespace quatd::drivers::chips::icm42688p
