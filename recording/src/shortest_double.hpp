// SPDX-License-Identifier: MIT
// write_shortest: the shortest text that reads back to the same double, laid out as
// std::to_chars lays it out (fixed from 1e-4 to below 1e16, exponent form outside), about
// twice as fast as libstdc++'s std::to_chars: the digits come from fmt's Dragonbox (Jeon,
// "Dragonbox: a new floating-point binary-to-decimal conversion algorithm", 2020), which
// gives the shortest significand closest to the value, the choice std::to_chars makes too.
#pragma once

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <fmt/format.h>

// fmt exports Dragonbox from its library as fmt::detail::dragonbox::to_decimal (fmt 8 to 11);
// any other fmt gets std::to_chars, which writes the same text.
#if defined(FMT_VERSION) && FMT_VERSION >= 80000 && FMT_VERSION < 120000
#define QUATD_SHORTEST_DRAGONBOX 1
#else
#define QUATD_SHORTEST_DRAGONBOX 0
#endif

namespace quatd::recording::detail {

/// The longest text write_shortest writes is 24 characters ("-2.2250738585072014e-308"); it
/// needs this much room at its destination, as it writes a few bytes past the end on the way.
inline constexpr std::size_t kShortestRoom = 48;

/// The text std::to_chars writes for `v` in the shortest round-trip form, fixed for
/// 1e-4 <= |v| < 1e16 (and for 0, inf and nan), scientific otherwise.
inline char* to_chars_shortest(char* first, double v) noexcept {
  const double a = std::fabs(v);
  const bool fixed = a == 0.0 || !std::isfinite(a) || (a >= 1e-4 && a < 1e16);
  return std::to_chars(first, first + kShortestRoom, v,
                       fixed ? std::chars_format::fixed : std::chars_format::scientific)
      .ptr;
}

inline constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/// The n decimal digits of `s` (s < 10^n) ending at `last`, two at a time.
inline void write_digits_backwards(char* last, std::uint64_t s) noexcept {
  // Eight digits per 64-bit division, the rest in 32-bit arithmetic.
  while (s >= 100000000) {
    auto low = static_cast<std::uint32_t>(s % 100000000);
    s /= 100000000;
    for (int i = 0; i < 4; ++i) {
      last -= 2;
      std::memcpy(last, kDigitPairs + 2 * (low % 100), 2);
      low /= 100;
    }
  }
  auto rest = static_cast<std::uint32_t>(s);
  while (rest >= 100) {
    last -= 2;
    std::memcpy(last, kDigitPairs + 2 * (rest % 100), 2);
    rest /= 100;
  }
  if (rest >= 10) {
    std::memcpy(last - 2, kDigitPairs + 2 * rest, 2);
  } else {
    last[-1] = static_cast<char>('0' + rest);
  }
}

inline int decimal_digits(std::uint64_t s) noexcept {
  static constexpr std::uint64_t kPow10[] = {1,
                                             10,
                                             100,
                                             1000,
                                             10000,
                                             100000,
                                             1000000,
                                             10000000,
                                             100000000,
                                             1000000000,
                                             10000000000,
                                             100000000000,
                                             1000000000000,
                                             10000000000000,
                                             100000000000000,
                                             1000000000000000,
                                             10000000000000000,
                                             100000000000000000,
                                             1000000000000000000,
                                             10000000000000000000u};
  // log10(2) ≈ 1233 / 4096 turns the bit count into the digit count, or one less.
  const int bits = 64 - std::countl_zero(s | 1);
  const int n = (bits * 1233) >> 12;
  return n + (s >= kPow10[n] ? 1 : 0);
}

/// Writes the shortest round-trip text of `v` at `first`, which must have kShortestRoom bytes
/// of room, and returns one past its end: the same text as to_chars_shortest.
inline char* write_shortest(char* first, double v) noexcept {
#if QUATD_SHORTEST_DRAGONBOX
  const double a = std::fabs(v);
  // Zero, inf and nan are rare: std::to_chars spells them.
  if (a == 0.0 || !std::isfinite(a)) return to_chars_shortest(first, v);
  const auto dec = fmt::detail::dragonbox::to_decimal(a);
  std::uint64_t significand = dec.significand;
  int exponent = dec.exponent;
  // Dragonbox removes trailing zeros already; stripping again costs one test when there are
  // none and keeps the layout below right whatever the policy of the fmt at hand.
  while (significand % 10 == 0) {
    significand /= 10;
    ++exponent;
  }
  const int n = decimal_digits(significand);
  char* p = first;
  if (std::signbit(v)) *p++ = '-';
  if (a >= 1e-4 && a < 1e16) {
    const int point = n + exponent;  // digits before the decimal point
    if (point <= 0) {
      // 0.ddd, 0.0ddd, ... 0.000ddd (|v| >= 1e-4): the digits go after the zeros, over the
      // ones not needed.
      std::memcpy(p, "0.000", 5);
      char* const end = p + 2 - point + n;
      write_digits_backwards(end, significand);
      return end;
    }
    if (exponent >= 0) {
      write_digits_backwards(p + n, significand);
      // At most 15 zeros (|v| < 1e16); the ones past the end are scratch.
      std::memset(p + n, '0', 16);
      return p + point;
    }
    // ddd.ddd: the digits, then those after the point (at most 16) one place to the right.
    write_digits_backwards(p + n, significand);
    std::memmove(p + point + 1, p + point, 16);
    p[point] = '.';
    return p + n + 1;
  }
  // d.ddde±XX: the digits one place to the right, the first moved back before the point.
  write_digits_backwards(p + n + 1, significand);
  p[0] = p[1];
  if (n > 1) {
    p[1] = '.';
    p += n + 1;
  } else {
    p += 1;
  }
  int e = exponent + n - 1;
  *p++ = 'e';
  *p++ = e < 0 ? '-' : '+';
  if (e < 0) e = -e;
  if (e >= 100) {
    *p++ = static_cast<char>('0' + e / 100);
    e %= 100;
  }
  std::memcpy(p, kDigitPairs + 2 * e, 2);
  return p + 2;
#else
  return to_chars_shortest(first, v);
#endif
}

}  // namespace quatd::recording::detail
