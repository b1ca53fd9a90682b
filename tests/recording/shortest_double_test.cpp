// SPDX-License-Identifier: MIT
// The writer's number formatting against std::to_chars, which wrote every number before: the
// text must be the same, byte for byte, for every double.
#include "shortest_double.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace quatd::recording {
namespace {

std::string shortest_text(double v) {
  // Room as the writer gives it, then a marker that a write past the room would overwrite.
  char buf[detail::kShortestRoom + 1];
  buf[detail::kShortestRoom] = '#';
  char* end = detail::write_shortest(buf, v);
  EXPECT_EQ(buf[detail::kShortestRoom], '#');
  return std::string(buf, end);
}

std::string to_chars_text(double v) {
  char buf[detail::kShortestRoom];
  return std::string(buf, detail::to_chars_shortest(buf, v));
}

void expect_as_to_chars(double v) {
  ASSERT_EQ(shortest_text(v), to_chars_text(v))
      << "bits 0x" << std::hex << std::bit_cast<std::uint64_t>(v);
}

TEST(ShortestDouble, WritesWhatToCharsWritesForTheEdgeCases) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (const double v : {0.0,
                         -0.0,
                         1.0,
                         -1.0,
                         0.5,
                         0.1,
                         0.3,
                         1e-4,
                         1e-5,
                         1e15,
                         1e16,
                         1e17,
                         9.999e15,
                         123456.0,
                         1e5,
                         -7e-7,
                         0.99984411,
                         1e22,
                         1e23,
                         1e308,
                         5e-324,
                         2.2250738585072014e-308,
                         std::numeric_limits<double>::max(),
                         std::numeric_limits<double>::min(),
                         std::numeric_limits<double>::denorm_min(),
                         std::numeric_limits<double>::epsilon(),
                         kInf,
                         -kInf,
                         std::numeric_limits<double>::quiet_NaN(),
                         -std::numeric_limits<double>::quiet_NaN(),
                         std::nextafter(1e-4, 0.0),
                         std::nextafter(1e-4, 1.0),
                         std::nextafter(1e16, 0.0),
                         std::nextafter(1e16, kInf),
                         9007199254740993.0,
                         4503599627370496.5,
                         0.30000000000000004,
                         30.002,
                         1.5e-4,
                         12.5,
                         100.25,
                         1234567890123456.7}) {
    expect_as_to_chars(v);
    expect_as_to_chars(-v);
  }
}

TEST(ShortestDouble, WritesWhatToCharsWritesAroundEveryPowerOfTen) {
  for (int e = -325; e <= 309; ++e) {
    const double p = std::pow(10.0, e);
    expect_as_to_chars(p);
    expect_as_to_chars(std::nextafter(p, 0.0));
    expect_as_to_chars(std::nextafter(p, std::numeric_limits<double>::infinity()));
    expect_as_to_chars(3.0 * p);
    expect_as_to_chars(-123.456 * p);
  }
}

TEST(ShortestDouble, WritesWhatToCharsWritesForRandomDoubles) {
  std::mt19937_64 rng(22);
  // Every bit pattern: all exponents, subnormals, nan payloads.
  for (int i = 0; i < 300000; ++i)
    expect_as_to_chars(std::bit_cast<double>(rng()));
  // What fusion writes: unit quaternion components, full precision, and their neighbourhood.
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < 300000; ++i)
    expect_as_to_chars(unit(rng) * std::pow(10.0, static_cast<double>(i % 24) - 8.0));
  // Few digits, as logs hold them (0.003195698, -40.7577, 30.002): short significands at every
  // place of the point.
  for (int i = 0; i < 300000; ++i) {
    const auto digits = static_cast<double>(rng() % 10000000);
    expect_as_to_chars(digits * std::pow(10.0, static_cast<double>(i % 30) - 18.0));
  }
  // Integers up to 2^53 and beyond, fixed up to 1e16.
  for (int i = 0; i < 100000; ++i)
    expect_as_to_chars(static_cast<double>(rng() >> (i % 64)));
}

}  // namespace
}  // namespace quatd::recording
