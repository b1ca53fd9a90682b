// SPDX-License-Identifier: MIT
// Probing against register models at various addresses.
#include "quatd/drivers/i2c/chip_probe.hpp"

#include <gtest/gtest.h>

#include "quatd/sim/chips/fake_i2c_adapter.hpp"
#include "quatd/sim/chips/icm42688p_model.hpp"
#include "quatd/sim/chips/mpu6xxx_model.hpp"
#include "rig.hpp"

namespace quatd::drivers::i2c {
namespace {

std::string probe_error(I2cAdapter& a, std::string_view chip, std::optional<std::uint8_t> addr) {
  try {
    probe_chip(a, chip, addr);
  } catch (const ChipError& e) {
    return e.what();
  }
  return "";
}

TEST(ChipProbe, AutoFindsAnMpu6050AtTheSecondAddress) {
  ManualClock clock;
  sim::Mpu6xxxModel m(sim::MpuVariant::kMpu6050, clock, test::motion);
  sim::FakeI2cAdapter a;
  a.attach(0x69, m);
  const auto r = probe_chip(a, "auto", std::nullopt);
  EXPECT_EQ(r.identity->chip, "mpu6050");
  EXPECT_EQ(r.address, 0x69);
}

TEST(ChipProbe, TellsTheIcm42688pFromTheMpuFamilyByWhoAmI) {
  ManualClock clock;
  sim::Icm42688pModel m(clock, test::motion);
  sim::FakeI2cAdapter a;
  a.attach(0x68, m);
  EXPECT_EQ(probe_chip(a, "auto", std::nullopt).identity->part, "ICM-42688-P");
}

TEST(ChipProbe, WrongWhoAmINamesTheValueAndTheExpectedOne) {
  ManualClock clock;
  sim::Mpu6xxxModel m(sim::MpuVariant::kMpu6050, clock, test::motion);
  m.set_who_am_i(0x12);
  sim::FakeI2cAdapter a;
  a.attach(0x68, m);
  const std::string e = probe_error(a, "mpu6050", 0x68);
  EXPECT_NE(e.find("0x12"), std::string::npos) << e;
  EXPECT_NE(e.find("0x68 for MPU-6050"), std::string::npos) << e;
}

TEST(ChipProbe, AKnownButDifferentPartIsNamedInTheError) {
  ManualClock clock;
  sim::Mpu6xxxModel m(sim::MpuVariant::kMpu6500, clock, test::motion);
  sim::FakeI2cAdapter a;
  a.attach(0x68, m);
  const std::string e = probe_error(a, "mpu9250", std::nullopt);
  EXPECT_NE(e.find("MPU-6500"), std::string::npos) << e;
  EXPECT_NE(e.find("chip=mpu6500"), std::string::npos) << e;
}

TEST(ChipProbe, AnEmptyBusListsEveryAddressTried) {
  sim::FakeI2cAdapter a("/dev/i2c-7");
  const std::string e = probe_error(a, "auto", std::nullopt);
  EXPECT_NE(e.find("/dev/i2c-7"), std::string::npos) << e;
  EXPECT_NE(e.find("0x68: no answer"), std::string::npos) << e;
  EXPECT_NE(e.find("0x69: no answer"), std::string::npos) << e;
}

TEST(ChipProbe, AnUnknownIdOnAutoIsReportedNotGuessed) {
  ManualClock clock;
  sim::Mpu6xxxModel m(sim::MpuVariant::kMpu6050, clock, test::motion);
  m.set_who_am_i(0x99);
  sim::FakeI2cAdapter a;
  a.attach(0x68, m);
  const std::string e = probe_error(a, "auto", std::nullopt);
  EXPECT_NE(e.find("0x75=0x99 (unknown)"), std::string::npos) << e;
}

}  // namespace
}  // namespace quatd::drivers::i2c
