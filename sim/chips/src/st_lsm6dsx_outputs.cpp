// SPDX-License-Identifier: MIT
// ST LSM6DSx output registers as the chip fills them (docs/driver-sources.md §1.6: ST
// sensitivities, not full scale / 32768).
#include "quatd/sim/chips/st_lsm6dsx_outputs.hpp"

#include <cmath>
#include <numbers>

#include "quatd/sim/chips/register_model.hpp"

namespace quatd::sim::st_lsm6dsx {
namespace {

constexpr double kG = 9.80665;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kOdrHz[11] = {0, 12.5, 26, 52, 104, 208, 416, 833, 1666, 3332, 6667};
constexpr double kAccelMg[4] = {0.061, 0.488, 0.122, 0.244};  // FS_XL 0..3

double gyro_mdps(std::uint8_t ctrl2) {
  if (ctrl2 & 0x02) return 4.375;  // FS_125
  constexpr double kFs[4] = {8.75, 17.5, 35.0, 70.0};
  return kFs[(ctrl2 >> 2) & 3];
}

}  // namespace

double odr_hz(int code) noexcept {
  return code >= 0 && code <= 10 ? kOdrHz[code] : 0.0;
}

std::int64_t nominal_period_ns(const std::array<std::uint8_t, 256>& regs) noexcept {
  const double g = odr_hz(regs[CTRL2_G] >> 4);
  const double a = odr_hz(regs[CTRL1_XL] >> 4);
  if (g == 0 || a == 0) return 0;
  return std::llround(1e9 / g);
}

void latch_outputs(std::array<std::uint8_t, 256>& regs, const drivers::Sample& s,
                   double temp_lsb_per_c) noexcept {
  const double gyro_lsb = 1000.0 / gyro_mdps(regs[CTRL2_G]) * kRadToDeg;  // LSB per rad/s
  const double accel_lsb = 1000.0 / kAccelMg[(regs[CTRL1_XL] >> 2) & 3] / kG;
  put_le16(&regs[OUTX_L_G + 0], quantise(s.gyro.x, gyro_lsb));
  put_le16(&regs[OUTX_L_G + 2], quantise(s.gyro.y, gyro_lsb));
  put_le16(&regs[OUTX_L_G + 4], quantise(s.gyro.z, gyro_lsb));
  put_le16(&regs[OUTX_L_A + 0], quantise(s.accel.x, accel_lsb));
  put_le16(&regs[OUTX_L_A + 2], quantise(s.accel.y, accel_lsb));
  put_le16(&regs[OUTX_L_A + 4], quantise(s.accel.z, accel_lsb));
  put_le16(&regs[OUT_TEMP_L], quantise(s.temp_c.value_or(25.0) - 25.0, temp_lsb_per_c));
}

}  // namespace quatd::sim::st_lsm6dsx
