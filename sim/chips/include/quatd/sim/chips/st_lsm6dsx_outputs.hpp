// SPDX-License-Identifier: MIT
// What sim's ST LSM6DSx models share: ODR codes, ST's sensitivities by CTRL1_XL / CTRL2_G and
// the output registers (temperature, gyro, accel; s16 LE), written from the chip's side
// (docs/driver-sources.md §1.6).
#pragma once

#include <array>
#include <cstdint>

#include "quatd/drivers/sample.hpp"

namespace quatd::sim::st_lsm6dsx {

inline constexpr std::uint8_t CTRL1_XL = 0x10, CTRL2_G = 0x11, CTRL3_C = 0x12, OUT_TEMP_L = 0x20,
                              OUTX_L_G = 0x22, OUTX_L_A = 0x28;

/// Hz for ODR code 1..10; 0 for 0 (off) and codes above 10.
double odr_hz(int code) noexcept;

/// The output period the gyro and accel ODR codes select, ns; 0 while either is off.
std::int64_t nominal_period_ns(const std::array<std::uint8_t, 256>& regs) noexcept;

/// Latches `s` into OUT_TEMP_L..OUTZ_H_A with the full scales in `regs` (T = raw /
/// temp_lsb_per_c + 25 °C; 25 °C when the feed has no temperature).
void latch_outputs(std::array<std::uint8_t, 256>& regs, const drivers::Sample& s,
                   double temp_lsb_per_c) noexcept;

}  // namespace quatd::sim::st_lsm6dsx
