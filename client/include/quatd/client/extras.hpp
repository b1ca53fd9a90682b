// SPDX-License-Identifier: MIT
// Record extras of socket protocol v1 (docs/protocol.md "Extras"): values a client asks for
// with watch "extras", beside the format's payload. One table for the daemon that writes them
// and every client that reads them; a new extra is one more entry (its bit is its index).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace quatd::client {

/// Bit numbers of the extras mask, in the order their values follow one another.
enum class Extra : std::uint8_t {
  kRate = 0,         ///< bias-corrected angular velocity, body frame, rad/s (3)
  kLinAcc = 1,       ///< gravity-free acceleration, body frame, m/s² (3)
  kLinAccEarth = 2,  ///< gravity-free acceleration, the watch's earth frame, m/s² (3)
  kUtc = 3,          ///< realtime (UTC) instant of the measurement, s since 1970 (1)
  kLatency = 4,      ///< measurement to publication, s (1)
  kCov = 5,          ///< orientation error covariance about the earth axes, rad², row-major (9)
};

struct ExtraInfo {
  std::string_view name;  ///< the JSON key and the name in watch "extras"
  std::size_t width;      ///< float64 values
};

/// Indexed by Extra.
inline constexpr std::array<ExtraInfo, 6> kExtras{{
    {"rate", 3},
    {"lin_acc", 3},
    {"lin_acc_earth", 3},
    {"utc", 1},
    {"latency", 1},
    {"cov", 9},
}};

[[nodiscard]] constexpr std::uint32_t extra_bit(Extra e) noexcept {
  return std::uint32_t{1} << static_cast<unsigned>(e);
}
/// Every extra this build knows.
inline constexpr std::uint32_t kKnownExtras = (std::uint32_t{1} << kExtras.size()) - 1;

/// The extra of a name; nullopt for a name the protocol does not define.
[[nodiscard]] constexpr std::optional<Extra> parse_extra(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kExtras.size(); ++i)
    if (kExtras[i].name == name) return static_cast<Extra>(i);
  return std::nullopt;
}

/// Values the known extras of `mask` take together.
[[nodiscard]] constexpr std::size_t extras_width(std::uint32_t mask) noexcept {
  std::size_t n = 0;
  for (std::size_t i = 0; i < kExtras.size(); ++i)
    if ((mask >> i) & 1u) n += kExtras[i].width;
  return n;
}

/// Where the values of `e` start among the extra values of a frame with `mask`.
[[nodiscard]] constexpr std::size_t extra_offset(std::uint32_t mask, Extra e) noexcept {
  return extras_width(mask & (extra_bit(e) - 1));
}

}  // namespace quatd::client
