// SPDX-License-Identifier: MIT
// parse_short_decimal: the common case of a log's numbers ("-0.003195698", "9.87871",
// "30.002000", "1e-3"), read in one pass, exactly as std::from_chars reads them.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace quatd::recording::detail {

constexpr bool is_digit(char c) noexcept {
  return static_cast<unsigned>(c - '0') < 10u;
}

// Eight ASCII digits at once, read as a little-endian word (the SWAR technique of simdjson and
// fast_float: Lemire, "Number parsing at a gigabyte per second", 2021).
constexpr bool is_eight_digits(std::uint64_t v) noexcept {
  return ((v & 0xF0F0F0F0F0F0F0F0) | (((v + 0x0606060606060606) & 0xF0F0F0F0F0F0F0F0) >> 4)) ==
         0x3333333333333333;
}

// How many of the word's eight bytes, from the first, are ASCII digits before another byte.
inline unsigned leading_digits(std::uint64_t v) noexcept {
  const std::uint64_t x = v ^ 0x3030303030303030;  // a digit byte becomes 0..9
  // High bit of each byte that is not 0..9 (the mask keeps the sum inside the byte).
  const std::uint64_t other =
      (((x & 0x7F7F7F7F7F7F7F7F) + 0x7676767676767676) | x) & 0x8080808080808080;
  return other == 0 ? 8u : static_cast<unsigned>(std::countr_zero(other)) / 8;
}

constexpr std::uint32_t eight_digits_value(std::uint64_t v) noexcept {
  constexpr std::uint64_t kMask = 0x000000FF000000FF;
  constexpr std::uint64_t kMul1 = 100 + (std::uint64_t{1000000} << 32);
  constexpr std::uint64_t kMul2 = 1 + (std::uint64_t{10000} << 32);
  v -= 0x3030303030303030;
  v = v * 10 + (v >> 8);  // pairs of digits
  return static_cast<std::uint32_t>((((v & kMask) * kMul1) + (((v >> 16) & kMask) * kMul2)) >> 32);
}

/// Bytes past a text's end that parse_short_decimal may read (and ignore).
inline constexpr std::size_t kShortDecimalPadding = 8;

/// The value of the n < 8 digits at the start of the word `chunk` (the rest of it any bytes):
/// moved to the top of the word, with '0's below them as leading zeros, so that no branch per
/// digit is needed.
constexpr std::uint32_t leading_digits_value(std::uint64_t chunk, unsigned n) noexcept {
  return n == 0 ? 0u
                : eight_digits_value((chunk << (64 - 8 * n)) | (0x3030303030303030 >> (8 * n)));
}

/// Reads a plain decimal number at `p`: an optional '-', digits with at most one '.', and an
/// optional exponent; at most 19 digits. Returns one past its last character and sets `out`,
/// or nullptr when the text is of any other form or the value is outside the exact case below:
/// the caller then reads it with std::from_chars, which also gives the error message. So every
/// value it returns is the one from_chars returns for the same text.
///
/// The text must end with a '\n' (a line of the reader's buffer) and kShortDecimalPadding bytes
/// past that '\n' must be readable: the digits are read eight at a time as a little-endian word
/// (on a big-endian machine one at a time), and a word may reach past the number, never past
/// the '\n' by more than that.
///
/// Exact because both the significand (at most 2^53) and the power of ten (at most 10^22)
/// are doubles without rounding, and one IEEE multiplication or division of two exact values
/// is correctly rounded (Clinger, "How to read floating point numbers accurately", PLDI 1990;
/// the fast path of every correct strtod).
[[gnu::always_inline]] inline const char* parse_short_decimal(const char* p, double& out) noexcept {
  static constexpr std::array<double, 23> kPow10 = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                                    1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                                    1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  constexpr std::uint64_t kMaxExact = std::uint64_t{1} << 53;
  static constexpr std::array<std::uint64_t, 9> kPow10Int = {
      1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000};
  const bool negative = *p == '-';
  p += negative ? 1 : 0;  // no branch either
  // Up to 19 digits fit in 64 bits; past that the sum may wrap, but such a number is
  // refused below, so the wrapped value is never used.
  std::uint64_t significand = 0;
  // The integer part is a digit or two in a log (30.002000, -40.7577): one at a time.
  const char* const int_begin = p;
  for (; is_digit(*p); ++p)
    significand = significand * 10 + static_cast<unsigned>(*p - '0');
  std::ptrdiff_t digits = p - int_begin;
  int exponent = 0;
  if (*p == '.') {
    const char* const frac_begin = ++p;
    if constexpr (std::endian::native == std::endian::little) {
      // Eight at a time, up to the first other byte; past 19 digits the count refuses it.
      for (;;) {
        std::uint64_t chunk = 0;
        std::memcpy(&chunk, p, 8);
        const unsigned n = leading_digits(chunk);
        if (n < 8) {
          significand = significand * kPow10Int[n] + leading_digits_value(chunk, n);
          p += n;
          break;
        }
        significand = significand * 100000000 + eight_digits_value(chunk);
        p += 8;
        if (p - frac_begin > 19) break;
      }
    }
    for (; is_digit(*p); ++p)
      significand = significand * 10 + static_cast<unsigned>(*p - '0');
    digits += p - frac_begin;
    exponent = -static_cast<int>(p - frac_begin);
  }
  if (digits == 0 || digits > 19 || significand > kMaxExact) return nullptr;
  const double magnitude = static_cast<double>(significand);
  if (*p != 'e' && *p != 'E') [[likely]] {
    // At most 19 digits after the point: within the exact powers. Zero stays zero.
    const double v = magnitude / kPow10[static_cast<std::size_t>(-exponent)];
    // The sign as a bit, not a branch: signs in a log are as good as random, and a branch on
    // them is mispredicted every other number. v >= +0, so this is -v when negative.
    out = std::bit_cast<double>(std::bit_cast<std::uint64_t>(v) |
                                (static_cast<std::uint64_t>(negative) << 63));
    return p;
  }
  ++p;
  const bool negative_exponent = *p == '-';
  if (*p == '-' || *p == '+') ++p;
  if (!is_digit(*p)) return nullptr;
  int e = 0;
  for (; is_digit(*p); ++p) {
    if (e > 9999) return nullptr;  // far outside the exact range anyway
    e = e * 10 + (*p - '0');
  }
  exponent += negative_exponent ? -e : e;
  double v = magnitude;
  if (significand != 0) {
    if (exponent >= 0 && exponent <= 22) {
      v *= kPow10[static_cast<std::size_t>(exponent)];
    } else if (exponent < 0 && exponent >= -22) {
      v /= kPow10[static_cast<std::size_t>(-exponent)];
    } else {
      return nullptr;
    }
  }
  out = negative ? -v : v;
  return p;
}

}  // namespace quatd::recording::detail
