// SPDX-License-Identifier: MIT
// choose_option: maps a URI option value onto a chip's list of register choices, or names the
// option, the part and what it can do.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "quatd/drivers/source_uri.hpp"

namespace quatd::drivers::i2c {

/// The index of `value` in `choices` (exact match); throws UriError
/// "option gyro_range=300 is not supported by the MPU-6050 (250, 500, 1000, 2000)".
template <class T, std::size_t N>
std::uint8_t choose_option(const T (&choices)[N], double value, std::string_view key,
                           std::string_view part) {
  for (std::size_t i = 0; i < N; ++i)
    if (static_cast<double>(choices[i]) == value) return static_cast<std::uint8_t>(i);
  std::string list;
  for (const auto& c : choices)
    list += fmt::format("{}{}", list.empty() ? "" : ", ", c);
  throw UriError(
      fmt::format("option {}={} is not supported by the {} ({})", key, value, part, list));
}

}  // namespace quatd::drivers::i2c
