// SPDX-License-Identifier: MIT
// Configuration-table helpers against a plain register array.
#include "quatd/drivers/i2c/register_config.hpp"

#include <gtest/gtest.h>

#include <array>

namespace quatd::drivers::i2c {
namespace {

class ArrayBus final : public RegisterBus {
 public:
  std::array<std::uint8_t, 256> regs{};
  bool fail = false;
  Result<void> read(std::uint8_t reg, std::span<std::uint8_t> out) override {
    if (fail) return error(std::errc::io_error);
    for (std::size_t i = 0; i < out.size(); ++i)
      out[i] = regs[(reg + i) & 0xFF];
    return {};
  }
  Result<void> write(std::uint8_t reg, std::span<const std::uint8_t> data) override {
    if (fail) return error(std::errc::io_error);
    for (std::size_t i = 0; i < data.size(); ++i)
      regs[(reg + i) & 0xFF] = data[i];
    return {};
  }
  std::string describe() const override { return "array"; }
};

TEST(RegisterConfig, ApplyKeepsBitsOutsideTheMasks) {
  ArrayBus bus;
  bus.regs[0x10] = 0b1010'0101;
  ASSERT_TRUE(apply_setting(bus, {0x10, 0b0000'0010, 0b0000'0001}));
  EXPECT_EQ(bus.regs[0x10], 0b1010'0110);
}

TEST(RegisterConfig, VerifyCountsRowsThatChanged) {
  ArrayBus bus;
  const RegisterSetting table[] = {{0x01, 0x80, 0x01}, {0x02, 0x00, 0xFF}, {0x03, 0x0F, 0x00}};
  ASSERT_TRUE(apply_table(bus, table));
  EXPECT_EQ(*verify_table(bus, table), 0u);
  bus.regs[0x01] = 0x81;  // a cleared bit came back
  bus.regs[0x03] = 0x07;  // a set bit went away
  EXPECT_EQ(*verify_table(bus, table), 2u);
}

TEST(RegisterConfig, BusErrorsAreReturnedNotSwallowed) {
  ArrayBus bus;
  bus.fail = true;
  const RegisterSetting table[] = {{0x01, 0x80, 0x01}};
  EXPECT_FALSE(apply_table(bus, table));
  EXPECT_FALSE(verify_table(bus, table));
}

TEST(RegisterConfig, ConfigTableFindsRowsByRegister) {
  ConfigTable t;
  t.add({0x10, 1, 2});
  t.add({0x20, 3, 4});
  ASSERT_NE(t.find(0x20), nullptr);
  EXPECT_EQ(t.find(0x20)->set, 3);
  EXPECT_EQ(t.find(0x30), nullptr);
  EXPECT_EQ(t.view().size(), 2u);
}

}  // namespace
}  // namespace quatd::drivers::i2c
