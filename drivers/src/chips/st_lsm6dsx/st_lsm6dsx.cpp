// SPDX-License-Identifier: MIT
// The LSM6DSx family's shared option mapping and output conversion.
#include "quatd/drivers/chips/st_lsm6dsx/st_lsm6dsx.hpp"

#include <numbers>

#include <fmt/format.h>

#include "quatd/drivers/i2c/option_choice.hpp"
#include "quatd/drivers/source_uri.hpp"

namespace quatd::drivers::chips::st_lsm6dsx {

namespace {
constexpr double kG = 9.80665;
constexpr int kAccelFs[4] = {2, 4, 8, 16};
constexpr std::uint8_t kAccelFsCode[4] = {0, 2, 3, 1};  // FS_XL for ±2, 4, 8, 16 g
constexpr int kGyroFs[5] = {125, 250, 500, 1000, 2000};
constexpr std::int64_t kTempPeriodNs = 100'000'000;
}  // namespace

Ranges choose_ranges(const i2c::ChipOptions& o, std::string_view part) {
  Ranges r;
  r.accel_fs = kAccelFsCode[i2c::choose_option(kAccelFs, o.accel_range_g, "accel_range", part)];
  r.gyro_index = i2c::choose_option(kGyroFs, o.gyro_range_dps, "gyro_range", part);
  return r;
}

std::uint8_t choose_odr_code(double rate_hz, std::uint8_t max_code, std::string_view part) {
  for (std::uint8_t code = 1; code <= max_code && code < 11; ++code)
    if (ODR_HZ[code] == rate_hz) return code;
  std::string list;
  for (std::uint8_t code = 1; code <= max_code && code < 11; ++code)
    list += fmt::format("{}{}", list.empty() ? "" : ", ", ODR_HZ[code]);
  throw UriError(
      fmt::format("option rate={} is not supported by the {} ({})", rate_hz, part, list));
}

void reject_lpf(double lpf_hz, std::string_view part) {
  if (lpf_hz > 0) {
    throw UriError(fmt::format(
        "option lpf={} is not supported by the {} driver yet (the default filter is used)", lpf_hz,
        part));
  }
}

Converter::Converter(const Ranges& r)
    : gyro_scale_(GYRO_MDPS_PER_LSB[r.gyro_index] * 1e-3 * std::numbers::pi / 180.0),
      accel_scale_(ACCEL_MG_PER_LSB[r.accel_fs] * 1e-3 * kG) {}

Sample Converter::sample(const std::int16_t (&raw)[6]) const {
  Sample s;
  s.gyro = fusion::Vec3{static_cast<double>(raw[0]), static_cast<double>(raw[1]),
                        static_cast<double>(raw[2])} *
           gyro_scale_;
  s.accel = fusion::Vec3{static_cast<double>(raw[3]), static_cast<double>(raw[4]),
                         static_cast<double>(raw[5])} *
            accel_scale_;
  for (const std::int16_t c : raw)
    if (c == 32767 || c == -32768) s.flags |= kSampleSaturated;
  return s;
}

Lsm6dsxDriver::Lsm6dsxDriver(std::unique_ptr<RegisterBus> bus,
                             std::shared_ptr<spdlog::logger> logger, std::uint8_t who_am_i,
                             double temp_lsb_per_c)
    : ChipDriver(std::move(bus), std::move(logger)),
      who_am_i_(who_am_i),
      temp_lsb_per_c_(temp_lsb_per_c) {}

Result<void> Lsm6dsxDriver::start_reset() {
  return bus_.write_u8(reg::CTRL3_C, CTRL3_C_SW_RESET | CTRL3_C_IF_INC);
}

std::int64_t Lsm6dsxDriver::reset_wait_ns() const {
  return RESET_WAIT_NS;
}

Result<bool> Lsm6dsxDriver::reset_complete() {
  auto id = check_identity(reg::WHO_AM_I, who_am_i_);
  if (!id || !*id) return id;
  auto c3 = bus_.read_u8(reg::CTRL3_C);
  if (!c3) return tl::unexpected(c3.error());
  return (*c3 & CTRL3_C_SW_RESET) == 0;
}

Result<void> Lsm6dsxDriver::update_temperature(std::int64_t now_ns) {
  if (now_ns < next_temp_ns_) return {};
  std::uint8_t t[2];
  if (auto r = bus_.read(reg::OUT_TEMP_L, t); !r) return r;
  temp_c_ = le16(t) / temp_lsb_per_c_ + TEMP_OFFSET;
  next_temp_ns_ = now_ns + kTempPeriodNs;
  return {};
}

}  // namespace quatd::drivers::chips::st_lsm6dsx
