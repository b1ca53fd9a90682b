// SPDX-License-Identifier: MIT
// Lsm6ds3: the ST LSM6DS3 / LSM6DSL driver, reading the untagged pattern FIFO (gyro then accel
// data set per sample, both undecimated) in continuous mode; data-ready on INT1 from the FIFO
// threshold (one pattern), which rises once per sample while the reader keeps the FIFO empty.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "quatd/drivers/chips/lsm6ds3/lsm6ds3_registers.hpp"
#include "quatd/drivers/i2c/chip_driver.hpp"
#include "quatd/drivers/i2c/register_config.hpp"

namespace quatd::drivers::chips {

struct Lsm6ds3Settings {
  std::uint8_t odr_code = 6;  ///< 416 Hz (gyro, accel and FIFO)
  double rate_hz = 416.0;
  st_lsm6dsx::Ranges ranges;  ///< ±16 g, ±2000 dps
  bool data_ready = false;    ///< FIFO threshold on INT1
};

/// The configuration table for `s` (CTRL3_C, CTRL1_XL, CTRL2_G, FIFO_CTRL1..5, INT1_CTRL).
constexpr i2c::ConfigTable lsm6ds3_configuration(const Lsm6ds3Settings& s);

/// Throws drivers::UriError naming the key; `lpf` must be 0 (not offered yet).
Lsm6ds3Settings lsm6ds3_settings(const i2c::ChipOptions& options, const lsm6ds3::Variant& v);

class Lsm6ds3 final : public st_lsm6dsx::Lsm6dsxDriver {
 public:
  /// `variant` = lsm6ds3::LSM6DS3 or lsm6ds3::LSM6DSL.
  Lsm6ds3(std::unique_ptr<RegisterBus> bus, const lsm6ds3::Variant& variant,
          const i2c::ChipOptions& options, std::shared_ptr<spdlog::logger> logger);

  [[nodiscard]] std::string_view part() const override { return variant_.part; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  /// `pattern_skipped_words`: FIFO words dropped to get back in step with the pattern.
  void extra_counters(std::vector<Counter>& out) const override;

 protected:
  [[nodiscard]] std::span<const i2c::RegisterSetting> configuration() const override;
  Result<std::int64_t> start_streaming(std::int64_t now_ns) override;
  Result<void> read_fifo(std::int64_t now_ns, std::vector<Sample>& out) override;
  Result<void> discard_fifo() override;

 private:
  const lsm6ds3::Variant& variant_;
  Lsm6ds3Settings settings_;
  i2c::ConfigTable table_;
  st_lsm6dsx::Converter convert_;
  std::int16_t set_[lsm6ds3::PATTERN_WORDS] = {};
  std::size_t set_words_ = 0;  // words of the current pattern collected so far
  std::vector<std::uint8_t> buf_;
  std::uint64_t skipped_words_ = 0;
};

constexpr i2c::ConfigTable lsm6ds3_configuration(const Lsm6ds3Settings& s) {
  using namespace lsm6ds3;
  i2c::ConfigTable t;
  // Block data update and register auto-increment; little-endian; INT active high, push-pull.
  t.add({reg::CTRL3_C, static_cast<std::uint8_t>(CTRL3_C_BDU | CTRL3_C_IF_INC),
         static_cast<std::uint8_t>(CTRL3_C_BOOT | CTRL3_C_H_LACTIVE | CTRL3_C_PP_OD | CTRL3_C_SIM |
                                   CTRL3_C_BLE | CTRL3_C_SW_RESET)});
  // BW_XL [1:0] = 0: it only applies with CTRL4_C XL_BW_SCAL_ODR, otherwise it follows the ODR.
  const std::uint8_t xl = st_lsm6dsx::ctrl1_xl(s.odr_code, s.ranges);
  t.add({reg::CTRL1_XL, xl, static_cast<std::uint8_t>(~xl)});
  const std::uint8_t g = st_lsm6dsx::ctrl2_g(s.odr_code, s.ranges);
  t.add({reg::CTRL2_G, g, static_cast<std::uint8_t>(~g & 0xFE)});
  // Threshold one pattern (for the INT1 edge); no timestamp/step data set.
  t.add({reg::FIFO_CTRL1, static_cast<std::uint8_t>(PATTERN_WORDS),
         static_cast<std::uint8_t>(~PATTERN_WORDS & 0xFF)});
  t.add({reg::FIFO_CTRL2, 0x00,
         static_cast<std::uint8_t>(FIFO_CTRL2_FTH_MASK | FIFO_CTRL2_TIMER_PEDO_FIFO_EN)});
  const std::uint8_t dec =
      static_cast<std::uint8_t>(FIFO_DEC_NONE << FIFO_CTRL3_DEC_GYRO_SHIFT | FIFO_DEC_NONE);
  t.add({reg::FIFO_CTRL3, dec, static_cast<std::uint8_t>(~dec & 0x3F)});
  t.add({reg::FIFO_CTRL4, 0x00, 0x7F});
  const std::uint8_t fifo =
      static_cast<std::uint8_t>(s.odr_code << FIFO_CTRL5_ODR_SHIFT | FIFO_MODE_CONTINUOUS);
  t.add({reg::FIFO_CTRL5, fifo, static_cast<std::uint8_t>(~fifo & 0x7F)});
  t.add({reg::INT1_CTRL, static_cast<std::uint8_t>(s.data_ready ? INT1_CTRL_FTH : 0),
         static_cast<std::uint8_t>(s.data_ready ? ~INT1_CTRL_FTH & 0xFF : 0xFF)});
  return t;
}

}  // namespace quatd::drivers::chips
