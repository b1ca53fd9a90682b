// SPDX-License-Identifier: MIT
// Typed stream records of socket protocol v1 (docs/protocol.md "JSON records" and "Binary
// frames"): one Record whichever encoding it came in.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "quatd/client/binary_frame.hpp"
#include "quatd/client/extras.hpp"

namespace quatd::client {

/// One ORIENTATION or SAMPLE record.
struct Record {
  FrameFormat format = FrameFormat::kQuaternion;  ///< which payload `values` holds
  std::uint64_t seq = 0;                          ///< sample counter since daemon start
  double t_s = 0.0;                               ///< seconds on the source's time line
  std::uint16_t flags = 0;                        ///< FrameFlag bits
  /// quaternion: w x y z; matrix: r00 … r22 row-major; euler: yaw pitch roll (rad);
  /// raw: gx gy gz (rad/s) ax ay az (m/s²) mx my mz (µT, NaN when not measured).
  std::array<double, 9> values{};
  std::size_t count = 0;         ///< how many of `values` are set (4, 9, 3 or 9)
  std::optional<double> temp_c;  ///< raw JSON records only, when measured (°C)
  /// The extras the record carries (Extra bits, watch "extras"), their values in bit order.
  std::uint32_t extras = 0;
  std::array<double, kMaxExtraValues> extra_values{};
  std::size_t extra_count = 0;

  [[nodiscard]] bool has(FrameFlag f) const noexcept { return (flags & f) != 0; }
  [[nodiscard]] std::span<const double> payload() const noexcept { return {values.data(), count}; }
  /// The values of extra `e` (kExtras[e].width of them); empty when the record has none.
  [[nodiscard]] std::span<const double> extra(Extra e) const noexcept {
    if (!(extras & extra_bit(e))) return {};
    const std::size_t at = extra_offset(extras, e);
    const std::size_t w = kExtras[static_cast<std::size_t>(e)].width;
    if (at + w > extra_count) return {};
    return {extra_values.data() + at, w};
  }
};

/// The protocol's flag names in bit order ("initializing", "rest", …, "rejected").
const std::vector<std::string_view>& flag_names() noexcept;
/// The names of the bits set in `flags`, in bit order.
std::vector<std::string_view> flag_names(std::uint16_t flags);
/// The bit of a flag name; nullopt for a name the protocol does not define.
std::optional<std::uint16_t> flag_bit(std::string_view name) noexcept;

/// The format name used by `watch` ("quaternion", "matrix", "euler", "raw").
std::string_view format_name(FrameFormat format) noexcept;
/// The format of a name; nullopt for anything else.
std::optional<FrameFormat> parse_format(std::string_view name) noexcept;

/// A decoded binary frame as a Record (t in seconds).
Record to_record(const Frame& frame) noexcept;
/// Parses one JSON line. nullopt when the line is another class (VERSION, WATCH, STATUS …);
/// throws std::runtime_error naming the problem for an ERROR record or a malformed
/// ORIENTATION / SAMPLE record.
std::optional<Record> parse_record(std::string_view json_line);

}  // namespace quatd::client
