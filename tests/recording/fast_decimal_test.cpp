// SPDX-License-Identifier: MIT
// The one-pass number reader against std::from_chars, which the log reader used for every cell
// before: wherever the short path answers, it must answer exactly as from_chars does.
#include "fast_decimal.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace quatd::recording {
namespace {

// The text as the log reader holds it: a line ending with '\n', then the padding the short
// path may read. The padding is digits, so that a read past the '\n' would show.
std::string as_line(const std::string& text) {
  return text + '\n' + std::string(detail::kShortDecimalPadding, '7');
}

// Checks one text; returns whether the short path took it.
bool short_path_agrees_with_from_chars(const std::string& text) {
  const std::string line = as_line(text);
  const char* first = line.data();
  const char* last = first + text.size();
  double fast = 0.0;
  const char* fast_end = detail::parse_short_decimal(first, fast);
  if (!fast_end) return false;
  double exact = 0.0;
  const auto [exact_end, ec] = std::from_chars(first, last, exact);
  EXPECT_EQ(ec, std::errc()) << "'" << text << "'";
  EXPECT_EQ(fast_end, exact_end) << "'" << text << "'";
  EXPECT_EQ(std::bit_cast<std::uint64_t>(fast), std::bit_cast<std::uint64_t>(exact))
      << "'" << text << "': " << fast << " vs " << exact;
  return true;
}

TEST(ShortDecimal, ReadsTheLogsUsualFormsExactly) {
  for (const char* t : {"0",
                        "-0",
                        "1",
                        "30.002000",
                        "0.003195698",
                        "-0.005326745",
                        "9.87871",
                        "-40.7577",
                        "0.99984411",
                        "-0.0031298313",
                        "1e-3",
                        "2.5E+7",
                        "1.",
                        ".5",
                        "-.25",
                        "0.1",
                        "0.3",
                        "4503599627370497",
                        "1e22",
                        "1e-22",
                        "12345678.12345678"}) {
    EXPECT_TRUE(short_path_agrees_with_from_chars(t)) << "'" << t << "' left to from_chars";
  }
}

TEST(ShortDecimal, LeavesEveryOtherFormToFromChars) {
  for (const char* t : {"",
                        "-",
                        ".",
                        "-.",
                        "e5",
                        "1e",
                        "1e+",
                        "1e-",
                        "nan",
                        "inf",
                        "-inf",
                        "+1",
                        "--1",
                        "1e23",
                        "1e-23",
                        "3.913601e-19",
                        "12345678901234567890",
                        "0.12345678901234567890",
                        "9007199254740993",
                        "1e99999999999",
                        "123456789012345678",
                        "1.7976931348623157",
                        "9007199254740993e-5",
                        "0.0000000000000000000000000001"}) {
    double v = 0.0;
    EXPECT_EQ(detail::parse_short_decimal(as_line(t).c_str(), v), nullptr) << "'" << t << "'";
  }
}

TEST(ShortDecimal, StopsWhereFromCharsStops) {
  for (const char* t : {"1,2", "0.5 ", "7x", "1.5.5", "2e5e5", "-3.25\r", "1e+5,", "0x1p3"}) {
    EXPECT_TRUE(short_path_agrees_with_from_chars(t)) << "'" << t << "'";
  }
}

TEST(ShortDecimal, AgreesWithFromCharsOnRandomDecimals) {
  std::mt19937_64 rng(20);
  auto pick = [&](int n) { return static_cast<int>(rng() % static_cast<std::uint64_t>(n)); };
  int taken = 0;
  constexpr int kTexts = 200000;
  for (int i = 0; i < kTexts; ++i) {
    std::string t;
    if (pick(3) == 0) t += '-';
    for (int k = pick(12); k > 0; --k)
      t += static_cast<char>('0' + pick(10));
    if (pick(4) != 0) {
      t += '.';
      for (int k = pick(16); k > 0; --k)
        t += static_cast<char>('0' + pick(10));
    }
    if (pick(4) == 0) {
      t += pick(2) ? 'e' : 'E';
      if (pick(2)) t += pick(2) ? '-' : '+';
      t += std::to_string(pick(40));
    }
    if (short_path_agrees_with_from_chars(t)) ++taken;
  }
  // Most of these are of the short form; the test would prove nothing if none were.
  EXPECT_GT(taken, kTexts / 2);
}

TEST(ShortDecimal, ReadsBackTheShortestTextOfRandomDoubles) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int i = 0; i < 100000; ++i) {
    const double v = unit(rng) * std::pow(10.0, static_cast<double>(i % 12) - 6.0);
    char buf[64];
    const auto end = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed).ptr;
    short_path_agrees_with_from_chars(std::string(buf, end));
  }
}

}  // namespace
}  // namespace quatd::recording
