// SPDX-License-Identifier: MIT
// RegisterSetting: one row of a chip's configuration table ({register, bits to set, bits to
// clear}), and the helpers that write a table, read it back and re-check it row by row.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "quatd/drivers/register_bus.hpp"
#include "quatd/drivers/result.hpp"

namespace quatd::drivers::i2c {

/// After configuration `(value & set) == set` and `(value & clear) == 0`; bits in neither mask
/// keep whatever the chip holds (reserved bits, status bits).
struct RegisterSetting {
  std::uint8_t reg = 0;
  std::uint8_t set = 0;
  std::uint8_t clear = 0;

  [[nodiscard]] constexpr bool matches(std::uint8_t value) const noexcept {
    return (value & set) == set && (value & clear) == 0;
  }
  [[nodiscard]] constexpr std::uint8_t applied_to(std::uint8_t value) const noexcept {
    return static_cast<std::uint8_t>((value & ~clear) | set);
  }
};

/// A configuration table of at most kCapacity rows whose content depends on the options, built
/// by constexpr functions (so the default table can be checked at compile time).
struct ConfigTable {
  static constexpr std::size_t kCapacity = 24;
  std::array<RegisterSetting, kCapacity> rows{};
  std::size_t size = 0;

  constexpr void add(RegisterSetting s) { rows[size++] = s; }
  [[nodiscard]] constexpr std::span<const RegisterSetting> view() const {
    return std::span<const RegisterSetting>(rows.data(), size);
  }
  /// The row for `reg`, or nullptr.
  [[nodiscard]] constexpr const RegisterSetting* find(std::uint8_t reg) const {
    for (std::size_t i = 0; i < size; ++i)
      if (rows[i].reg == reg) return &rows[i];
    return nullptr;
  }
};

/// Read-modify-write of one row.
Result<void> apply_setting(RegisterBus& bus, const RegisterSetting& s);

/// Reads the row's register back: true when it matches.
Result<bool> check_setting(RegisterBus& bus, const RegisterSetting& s);

/// Applies every row in order; stops at the first bus error.
Result<void> apply_table(RegisterBus& bus, std::span<const RegisterSetting> table);

/// Reads every row back; the number of rows that do not match (0 = configuration verified).
Result<std::size_t> verify_table(RegisterBus& bus, std::span<const RegisterSetting> table);

}  // namespace quatd::drivers::i2c
