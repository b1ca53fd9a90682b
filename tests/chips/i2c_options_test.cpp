// SPDX-License-Identifier: MIT
#include "quatd/drivers/i2c/i2c_options.hpp"

#include <gtest/gtest.h>

#include "quatd/drivers/chips/bmi160/bmi160.hpp"
#include "quatd/drivers/chips/icm42688p/icm42688p.hpp"
#include "quatd/drivers/chips/lsm6ds3/lsm6ds3.hpp"
#include "quatd/drivers/chips/lsm6dsox/lsm6dsox.hpp"
#include "quatd/drivers/chips/mpu6xxx/mpu6xxx.hpp"
#include "quatd/drivers/i2c/chip_probe.hpp"

namespace quatd::drivers::i2c {
namespace {

I2cOptions parse(const std::string& s) {
  return parse_i2c_options(SourceUri::parse(s));
}

std::string error_of(const std::string& s) {
  try {
    parse(s);
  } catch (const UriError& e) {
    return e.what();
  }
  return "";
}

// Without rate=, every chip runs at a rate it has, the one nearest 1 kHz (1000 Hz itself is
// not a BMI160 or ST rate, so one number cannot be everyone's default).
TEST(I2cOptions, WithoutRateEveryChipConfiguresAtARateItHas) {
  const ChipOptions o = parse("i2c:/dev/i2c-1").chip_options;
  EXPECT_DOUBLE_EQ(chips::bmi160_settings(o).rate_hz, 800.0);
  EXPECT_DOUBLE_EQ(chips::icm42688p_settings(o).rate_hz, 1000.0);
  EXPECT_DOUBLE_EQ(chips::lsm6dsox_settings(o).rate_hz, 833.0);
  EXPECT_DOUBLE_EQ(chips::lsm6ds3_settings(o, chips::lsm6ds3::LSM6DS3).rate_hz, 833.0);
  EXPECT_DOUBLE_EQ(chips::lsm6ds3_settings(o, chips::lsm6ds3::LSM6DSL).rate_hz, 833.0);
  for (const auto& id : kChipIdentities) {
    if (id.family == ChipFamily::kMpu6xxx) {
      EXPECT_EQ(chips::mpu6xxx_settings(id, o).smplrt_div, 0) << id.part;  // 1 kHz / (1 + 0)
    }
  }
}

TEST(I2cOptions, ParsesEveryOption) {
  const auto o = parse(
      "i2c:/dev/i2c-1?chip=mpu9250&addr=0x69&rate=200&drdy=gpiochip0:17&gyro_range=500&"
      "accel_range=4&lpf=41&mag=0&check_ms=250");
  EXPECT_EQ(o.bus_path, "/dev/i2c-1");
  EXPECT_EQ(o.chip, "mpu9250");
  ASSERT_TRUE(o.address);
  EXPECT_EQ(*o.address, 0x69);
  ASSERT_TRUE(o.drdy);
  EXPECT_EQ(o.drdy->chip, "gpiochip0");
  EXPECT_EQ(o.drdy->offset, 17u);
  EXPECT_DOUBLE_EQ(o.chip_options.rate_hz, 200.0);
  EXPECT_EQ(o.chip_options.gyro_range_dps, 500);
  EXPECT_EQ(o.chip_options.accel_range_g, 4);
  EXPECT_DOUBLE_EQ(o.chip_options.lpf_hz, 41.0);
  EXPECT_FALSE(o.chip_options.mag);
  EXPECT_EQ(o.check_interval_ns, 250'000'000);
}

TEST(I2cOptions, DefaultsAreAutoProbingAtTheChipsOwnDefaultRate) {
  const auto o = parse("i2c:/dev/i2c-3");
  EXPECT_EQ(o.chip, "auto");
  EXPECT_FALSE(o.address);
  EXPECT_FALSE(o.drdy);
  EXPECT_DOUBLE_EQ(o.chip_options.rate_hz, 0.0);
  EXPECT_EQ(o.chip_options.gyro_range_dps, 2000);
  EXPECT_EQ(o.chip_options.accel_range_g, 16);
}

TEST(I2cOptions, ATypoIsNamed) {
  EXPECT_NE(error_of("i2c:/dev/i2c-1?gyro_rnage=500").find("gyro_rnage"), std::string::npos);
}

TEST(I2cOptions, BadValuesAreNamed) {
  EXPECT_NE(error_of("i2c:/dev/i2c-1?addr=0x80").find("addr"), std::string::npos);
  EXPECT_NE(error_of("i2c:/dev/i2c-1?drdy=17").find("drdy"), std::string::npos);
  EXPECT_NE(error_of("i2c:/dev/i2c-1?drdy=gpiochip0:x").find("drdy"), std::string::npos);
  EXPECT_NE(error_of("i2c:/dev/i2c-1?chip=bmi999").find("bmi999"), std::string::npos);
  EXPECT_NE(error_of("i2c:/dev/i2c-1?rate=fast").find("rate"), std::string::npos);
  EXPECT_NE(error_of("i2c:?chip=auto").find("bus path"), std::string::npos);
}

}  // namespace
}  // namespace quatd::drivers::i2c
