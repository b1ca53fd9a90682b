// SPDX-License-Identifier: MIT
// AKM AK8963 magnetometer (the second die of the MPU-9250/9255), datasheet names.
// Values: docs/driver-sources.md §1.3 (LNX-MPU inv_mpu_magn.c ✔, PX4 AKM_AK8963_registers.hpp ✔).
#pragma once

#include <cstdint>

namespace quatd::drivers::chips::ak8963 {

inline constexpr std::uint8_t I2C_ADDRESS = 0x0C;

namespace reg {
inline constexpr std::uint8_t WIA = 0x00;
inline constexpr std::uint8_t ST1 = 0x02;
inline constexpr std::uint8_t HXL = 0x03;  // ..HZH 0x08, s16 little-endian
inline constexpr std::uint8_t ST2 = 0x09;  // reading it releases the data registers
inline constexpr std::uint8_t CNTL1 = 0x0A;
inline constexpr std::uint8_t CNTL2 = 0x0B;
inline constexpr std::uint8_t ASAX = 0x10;  // ASAY 0x11, ASAZ 0x12 (fuse ROM)
}  // namespace reg

inline constexpr std::uint8_t WIA_VALUE = 0x48;
inline constexpr std::uint8_t ST1_DRDY = 1u << 0;
inline constexpr std::uint8_t ST1_DOR = 1u << 1;
inline constexpr std::uint8_t ST2_HOFL = 1u << 3;  // magnetic overflow: discard the reading
inline constexpr std::uint8_t ST2_BITM = 1u << 4;
inline constexpr std::uint8_t CNTL1_BIT_16 = 1u << 4;
inline constexpr std::uint8_t CNTL1_MODE_MASK = 0x0F;
inline constexpr std::uint8_t CNTL1_MODE_POWER_DOWN = 0x00;
inline constexpr std::uint8_t CNTL1_MODE_CONTINUOUS_8HZ = 0x02;
inline constexpr std::uint8_t CNTL1_MODE_CONTINUOUS_100HZ = 0x06;
inline constexpr std::uint8_t CNTL1_MODE_FUSE_ROM = 0x0F;
inline constexpr std::uint8_t CNTL2_SRST = 1u << 0;

/// 0.15 µT/LSB in 16-bit mode; H_adj = H · (1 + (ASA − 128) / 256) (LNX-MPU ✔).
inline constexpr double SENSITIVITY_UT_PER_LSB = 0.15;

}  // namespace quatd::drivers::chips::ak8963
