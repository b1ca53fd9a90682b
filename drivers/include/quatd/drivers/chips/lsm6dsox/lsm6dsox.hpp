// SPDX-License-Identifier: MIT
// Lsm6dsox: the ST LSM6DSO/LSM6DSOX driver, reading the tagged FIFO (gyro and accel words at the
// same batch rate, paired into samples) in continuous mode, data-ready on INT1 as a pulse.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "quatd/drivers/chips/lsm6dsox/lsm6dsox_registers.hpp"
#include "quatd/drivers/i2c/chip_driver.hpp"
#include "quatd/drivers/i2c/register_config.hpp"

namespace quatd::drivers::chips {

struct Lsm6dsoxSettings {
  std::uint8_t odr_code = 6;  ///< 416 Hz
  double rate_hz = 416.0;
  st_lsm6dsx::Ranges ranges;  ///< ±16 g, ±2000 dps
  bool data_ready = false;
};

constexpr i2c::ConfigTable lsm6dsox_configuration(const Lsm6dsoxSettings& s);

/// Throws drivers::UriError naming the key; `lpf` must be 0 (not offered yet).
Lsm6dsoxSettings lsm6dsox_settings(const i2c::ChipOptions& options);

class Lsm6dsox final : public st_lsm6dsx::Lsm6dsxDriver {
 public:
  Lsm6dsox(std::unique_ptr<RegisterBus> bus, const i2c::ChipOptions& options,
           std::shared_ptr<spdlog::logger> logger);

  [[nodiscard]] std::string_view part() const override { return "LSM6DSOX"; }
  [[nodiscard]] std::int64_t nominal_period_ns() const override;
  void extra_counters(std::vector<Counter>& out) const override;

 protected:
  [[nodiscard]] std::span<const i2c::RegisterSetting> configuration() const override;
  Result<std::int64_t> start_streaming(std::int64_t now_ns) override;
  Result<void> read_fifo(std::int64_t now_ns, std::vector<Sample>& out) override;
  Result<void> discard_fifo() override;

 private:
  Lsm6dsoxSettings settings_;
  i2c::ConfigTable table_;
  st_lsm6dsx::Converter convert_;
  std::optional<std::array<std::int16_t, 3>> pending_gyro_;
  std::optional<std::array<std::int16_t, 3>> pending_accel_;
  std::vector<std::uint8_t> buf_;
  std::uint64_t unpaired_words_ = 0;
};

constexpr i2c::ConfigTable lsm6dsox_configuration(const Lsm6dsoxSettings& s) {
  using namespace lsm6dsox;
  i2c::ConfigTable t;
  // Block data update and register auto-increment; INT active high, push-pull.
  t.add({reg::CTRL3_C, static_cast<std::uint8_t>(CTRL3_C_BDU | CTRL3_C_IF_INC),
         static_cast<std::uint8_t>(CTRL3_C_BOOT | CTRL3_C_H_LACTIVE | CTRL3_C_PP_OD | CTRL3_C_SIM |
                                   CTRL3_C_SW_RESET)});
  const std::uint8_t xl = ctrl1_xl(s.odr_code, s.ranges);
  t.add({reg::CTRL1_XL, xl, static_cast<std::uint8_t>(~xl & 0xFE)});
  const std::uint8_t g = ctrl2_g(s.odr_code, s.ranges);
  t.add({reg::CTRL2_G, g, static_cast<std::uint8_t>(~g & 0xFE)});
  // Both sensors batched at the output rate; no temperature or timestamp words.
  const std::uint8_t bdr = static_cast<std::uint8_t>(s.odr_code << 4 | s.odr_code);
  t.add({reg::FIFO_CTRL3, bdr, static_cast<std::uint8_t>(~bdr)});
  t.add({reg::FIFO_CTRL4, FIFO_MODE_CONTINUOUS, static_cast<std::uint8_t>(0xF8 | 0x01)});
  t.add({reg::COUNTER_BDR_REG1, COUNTER_BDR_REG1_DATAREADY_PULSED, 0x00});
  t.add({reg::INT1_CTRL, static_cast<std::uint8_t>(s.data_ready ? INT1_CTRL_DRDY_G : 0),
         static_cast<std::uint8_t>(s.data_ready ? 0xFD : 0xFF)});
  return t;
}

}  // namespace quatd::drivers::chips
