// SPDX-License-Identifier: MIT
// Frames are written byte by byte in little-endian order, so the layout does not depend on the
// host's endianness or on struct padding.
#include "quatd/client/binary_frame.hpp"

#include <bit>
#include <cstring>

namespace quatd::client {
namespace {

void put_u64(std::uint8_t* p, std::uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i)
    p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint64_t get_u64(const std::uint8_t* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i)
    v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}

void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i)
    p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

}  // namespace

std::size_t frame_payload_count(std::uint8_t format) noexcept {
  switch (static_cast<FrameFormat>(format & static_cast<std::uint8_t>(~kFrameHasExtras))) {
    case FrameFormat::kQuaternion:
      return 4;
    case FrameFormat::kMatrix:
      return 9;
    case FrameFormat::kEuler:
      return 3;
    case FrameFormat::kRaw:
      return 9;
  }
  return 0;
}

std::size_t frame_size(std::span<const std::uint8_t> head) noexcept {
  if (head.size() < kFrameHeaderSize) return kFrameHeaderSize;
  const std::uint8_t format = head[5];
  const std::size_t n = frame_payload_count(format);
  if (n == 0) return 0;
  const std::size_t base = kFrameHeaderSize + 8 * n;
  if (!(format & kFrameHasExtras)) return base;
  if (head.size() < base + kFrameExtrasHeaderSize) return base + kFrameExtrasHeaderSize;
  const std::uint32_t m = get_u32(head.data() + base + 4);
  if (m > kMaxExtraValues) return 0;
  return base + kFrameExtrasHeaderSize + 8 * std::size_t{m};
}

std::size_t encoded_size(const Frame& f) noexcept {
  const std::size_t base =
      kFrameHeaderSize + 8 * frame_payload_count(static_cast<std::uint8_t>(f.format));
  return f.extras == 0 ? base : base + kFrameExtrasHeaderSize + 8 * f.extra_count;
}

void encode_frame(const Frame& f, std::span<std::uint8_t> out) noexcept {
  const auto fmt = static_cast<std::uint8_t>(static_cast<std::uint8_t>(f.format) |
                                             (f.extras != 0 ? kFrameHasExtras : 0));
  std::uint8_t* p = out.data();
  std::memcpy(p, kFrameMagic.data(), 4);
  p[4] = kFrameVersion;
  p[5] = fmt;
  p[6] = static_cast<std::uint8_t>(f.flags & 0xff);
  p[7] = static_cast<std::uint8_t>(f.flags >> 8);
  put_u64(p + 8, f.seq);
  put_u64(p + 16, static_cast<std::uint64_t>(f.t_ns));
  const std::size_t n = frame_payload_count(fmt);
  for (std::size_t i = 0; i < n; ++i)
    put_u64(p + kFrameHeaderSize + 8 * i, std::bit_cast<std::uint64_t>(f.values[i]));
  if (f.extras == 0) return;
  std::uint8_t* x = p + kFrameHeaderSize + 8 * n;
  put_u32(x, f.extras);
  put_u32(x + 4, static_cast<std::uint32_t>(f.extra_count));
  for (std::size_t i = 0; i < f.extra_count; ++i)
    put_u64(x + kFrameExtrasHeaderSize + 8 * i, std::bit_cast<std::uint64_t>(f.extra_values[i]));
}

std::optional<Frame> decode_frame(std::span<const std::uint8_t> b) noexcept {
  if (b.size() < kFrameHeaderSize || std::memcmp(b.data(), kFrameMagic.data(), 4) != 0 ||
      b[4] != kFrameVersion)
    return std::nullopt;
  const std::size_t n = frame_payload_count(b[5]);
  if (n == 0 || b.size() != frame_size(b)) return std::nullopt;
  Frame f;
  f.format = static_cast<FrameFormat>(b[5] & static_cast<std::uint8_t>(~kFrameHasExtras));
  f.flags = static_cast<std::uint16_t>(b[6] | (b[7] << 8));
  f.seq = get_u64(b.data() + 8);
  f.t_ns = static_cast<std::int64_t>(get_u64(b.data() + 16));
  f.count = n;
  for (std::size_t i = 0; i < n; ++i)
    f.values[i] = std::bit_cast<double>(get_u64(b.data() + kFrameHeaderSize + 8 * i));
  if (!(b[5] & kFrameHasExtras)) return f;
  const std::uint8_t* x = b.data() + kFrameHeaderSize + 8 * n;
  f.extras = get_u32(x);
  f.extra_count = get_u32(x + 4);  // bounded by frame_size() above
  for (std::size_t i = 0; i < f.extra_count; ++i)
    f.extra_values[i] = std::bit_cast<double>(get_u64(x + kFrameExtrasHeaderSize + 8 * i));
  return f;
}

}  // namespace quatd::client
