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

/// The eight decimal digits of x < 10^8 (with leading zeros) as the ASCII bytes of a
/// little-endian word, all at once: x / 10^4 and x % 10^4 in two 32-bit lanes, each split into
/// pairs in 16-bit lanes, each pair into digits in bytes; a division by 100 as a multiplication
/// by 10486 / 2^20 (exact below 43699), by 10 as 103 / 2^10 (exact below 179). Paul Khuong,
/// "How to print integers really fast", 2017.
constexpr std::uint64_t eight_digits_ascii(std::uint32_t x) noexcept {
  const std::uint64_t merged = (x / 10000) | (std::uint64_t{x % 10000} << 32);
  const std::uint64_t hundreds_hi = ((merged * 10486) >> 20) & 0x0000007F0000007F;
  const std::uint64_t hundreds = ((merged - 100 * hundreds_hi) << 16) | hundreds_hi;
  const std::uint64_t tens = ((hundreds * 103) >> 10) & 0x000F000F000F000F;
  const std::uint64_t digits = ((hundreds - 10 * tens) << 8) | tens;
  return digits + 0x3030303030303030;
}

/// The 17 decimal digits of s < 10^17, with leading zeros, at out[0..17).
inline void seventeen_digits(char* out, std::uint64_t s) noexcept {
  const std::uint64_t top = s / 100000000;
  const auto low = static_cast<std::uint32_t>(s % 100000000);
  const auto first = static_cast<std::uint32_t>(top / 100000000);
  const auto mid = static_cast<std::uint32_t>(top % 100000000);
  out[0] = static_cast<char>('0' + first);
  if constexpr (std::endian::native == std::endian::little) {
    const std::uint64_t m = eight_digits_ascii(mid), l = eight_digits_ascii(low);
    std::memcpy(out + 1, &m, 8);
    std::memcpy(out + 9, &l, 8);
  } else {
    std::uint32_t parts[2] = {mid, low};
    for (int k = 0; k < 2; ++k) {
      for (int i = 3; i >= 0; --i) {
        std::memcpy(out + 1 + 8 * k + 2 * i, kDigitPairs + 2 * (parts[k] % 100), 2);
        parts[k] /= 100;
      }
    }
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
  const int n = decimal_digits(significand);  // at most 17
  // The digits at digits[17 - n, 17), then zeros: the copies below are of fixed length (a
  // variable one is a call) and may take bytes past the last digit, which the text then
  // overwrites or leaves past its end.
  char digits[40];
  seventeen_digits(digits, significand);
  std::memset(digits + 17, '0', 23);
  const char* const d = digits + 17 - n;
  char* p = first;
  // Without a branch: the signs of a quaternion's components are as good as random.
  *p = '-';
  p += std::signbit(v) ? 1 : 0;
  if (a >= 1e-4 && a < 1e16) {
    const int point = n + exponent;  // digits before the decimal point
    if (point <= 0) {
      // 0.ddd, 0.0ddd, ... 0.000ddd (|v| >= 1e-4): the digits after the zeros needed.
      std::memcpy(p, "0.000", 5);
      std::memcpy(p + 2 - point, d, 17);
      return p + 2 - point + n;
    }
    if (exponent >= 0) {
      // ddd000: at most 16 characters (|v| < 1e16), the zeros from digits[17, 40).
      std::memcpy(p, d, 16);
      return p + point;
    }
    // ddd.ddd: at most 16 digits after the point (one at least before it).
    std::memcpy(p, d, 16);
    p[point] = '.';
    std::memcpy(p + point + 1, d + point, 16);
    return p + n + 1;
  }
  // d.ddde±XX
  p[0] = d[0];
  if (n > 1) {
    p[1] = '.';
    std::memcpy(p + 2, d + 1, 16);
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
