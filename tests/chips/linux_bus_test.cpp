// SPDX-License-Identifier: MIT
// The Linux bus implementations on a machine without I2C or GPIO hardware: only their error
// paths can be exercised here (docs/driver-sources.md §3.3).
#include <gtest/gtest.h>

#include <cerrno>
#include <sstream>
#include <system_error>

#include "quatd/drivers/i2c/i2c_source.hpp"
#include "quatd/drivers/linux/gpiod_data_ready_line.hpp"
#include "quatd/drivers/linux/linux_i2c_adapter.hpp"
#include "rig.hpp"

namespace quatd::drivers::linux_io {
namespace {

TEST(LinuxI2cAdapter, AMissingBusGivesAnErrorNamingThePath) {
  try {
    LinuxI2cAdapter a("/dev/i2c-does-not-exist");
    FAIL() << "opened a bus that does not exist";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code().value(), ENOENT);
    EXPECT_NE(std::string(e.what()).find("/dev/i2c-does-not-exist"), std::string::npos);
  }
}

TEST(LinuxI2cAdapter, ANonI2cDeviceIsRejectedClearly) {
  try {
    LinuxI2cAdapter a("/dev/null");
    FAIL() << "/dev/null accepted as an I2C adapter";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code().value(), ENOTTY);
    EXPECT_NE(std::string(e.what()).find("/dev/null is not an I2C adapter"), std::string::npos)
        << e.what();
  }
}

TEST(GpiodDataReadyLine, AMissingChipGivesAnErrorNamingChipAndLine) {
  try {
    GpiodDataReadyLine l("gpiochip-none", 17);
    FAIL() << "opened a GPIO chip that does not exist";
  } catch (const std::system_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("gpiochip-none"), std::string::npos) << what;
    EXPECT_NE(what.find("gpiochip-none:17"), std::string::npos) << what;
  }
}

TEST(MakeI2cSource, ATypoIsReportedBeforeAnyDeviceIsOpened) {
  MonotonicClock clock;
  std::ostringstream log;
  EXPECT_THROW(i2c::make_i2c_source(SourceUri::parse("i2c:/dev/null?rat=100"), clock,
                                    test::test_logger(log)),
               UriError);
}

TEST(MakeI2cSource, AMissingBusIsASystemErrorNamingThePath) {
  MonotonicClock clock;
  std::ostringstream log;
  try {
    i2c::make_i2c_source(SourceUri::parse("i2c:/dev/i2c-none?rate=100"), clock,
                         test::test_logger(log));
    FAIL();
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/i2c-none"), std::string::npos);
  }
}

}  // namespace
}  // namespace quatd::drivers::linux_io
