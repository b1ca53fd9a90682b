// SPDX-License-Identifier: MIT
// The binary record layout of socket protocol v1 (docs/protocol.md "Binary frames"): shared by
// the daemon that writes frames and every client that reads them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

namespace quatd::client {

/// "QATD" as the first four bytes of every frame.
inline constexpr std::array<std::uint8_t, 4> kFrameMagic{'Q', 'A', 'T', 'D'};
inline constexpr std::uint8_t kFrameVersion = 1;
/// magic(4) version(1) format(1) flags(2) seq(8) t_ns(8).
inline constexpr std::size_t kFrameHeaderSize = 24;

/// Values of the format byte.
enum class FrameFormat : std::uint8_t {
  kQuaternion = 1,  ///< payload w, x, y, z
  kMatrix = 2,      ///< payload r00 … r22, row-major
  kEuler = 3,       ///< payload yaw, pitch, roll (rad)
  kRaw = 4,         ///< payload gx gy gz (rad/s) ax ay az (m/s²) mx my mz (µT, NaN if absent)
};

/// Bits of the flags field, the same names as the JSON `flags` array.
enum FrameFlag : std::uint16_t {
  kFlagInitializing = 1u << 0,
  kFlagRest = 1u << 1,
  kFlagAccelRejected = 1u << 2,
  kFlagMagRejected = 1u << 3,
  kFlagNoMag = 1u << 4,
  kFlagStale = 1u << 5,
  kFlagRejected = 1u << 6,  ///< the filter rejected this sample (non-finite, time not increasing)
};

/// Number of float64 values after the header; 0 for an unknown format byte.
std::size_t frame_payload_count(std::uint8_t format) noexcept;
/// Whole frame size in bytes; 0 for an unknown format byte.
inline std::size_t frame_size(std::uint8_t format) noexcept {
  const std::size_t n = frame_payload_count(format);
  return n == 0 ? 0 : kFrameHeaderSize + 8 * n;
}

struct Frame {
  FrameFormat format = FrameFormat::kQuaternion;
  std::uint16_t flags = 0;
  std::uint64_t seq = 0;
  std::int64_t t_ns = 0;
  std::array<double, 9> values{};  ///< the first frame_payload_count(format) are set
  std::size_t count = 0;
};

/// Decodes one whole frame; nullopt when the magic, version, format or size is wrong.
std::optional<Frame> decode_frame(std::span<const std::uint8_t> bytes) noexcept;

/// Appends the little-endian encoding of a frame to `out` (out must hold frame_size bytes).
void encode_frame(const Frame& frame, std::span<std::uint8_t> out) noexcept;

}  // namespace quatd::client
