// SPDX-License-Identifier: MIT
#include "quatd/drivers/i2c/i2c_options.hpp"

#include <gtest/gtest.h>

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

TEST(I2cOptions, DefaultsAreAutoProbingAt1kHz) {
  const auto o = parse("i2c:/dev/i2c-3");
  EXPECT_EQ(o.chip, "auto");
  EXPECT_FALSE(o.address);
  EXPECT_FALSE(o.drdy);
  EXPECT_DOUBLE_EQ(o.chip_options.rate_hz, 1000.0);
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
