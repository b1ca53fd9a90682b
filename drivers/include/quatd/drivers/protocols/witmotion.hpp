// SPDX-License-Identifier: MIT
// WitMotion standard protocol (WT901, JY901, HWT905 …): 11-byte frames 0x55 TYPE D0..D7 SUM,
// four little-endian s16 words, SUM = low byte of the sum of bytes 0–9
// (WITMOTION/WitStandardProtocol_JY901 wit_c_sdk.c, REG.h; see docs/drivers.md).
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "quatd/drivers/protocols/protocol.hpp"

namespace quatd::drivers::protocols::witmotion {

constexpr std::uint8_t kHeader = 0x55;
constexpr std::size_t kFrameSize = 11;

/// Frame TYPE bytes (REG.h). Only the ones quatd decodes are listed; 0x55–0x5F are skipped.
enum FrameType : std::uint8_t {
  kTime = 0x50,        ///< YY MM DD hh mm ss ms(u16): the module's RTC, not used for timing
  kAccel = 0x51,       ///< ax, ay, az, temperature
  kGyro = 0x52,        ///< wx, wy, wz, (model-specific)
  kAngle = 0x53,       ///< roll, pitch, yaw, version
  kMag = 0x54,         ///< hx, hy, hz, (model-specific)
  kQuaternion = 0x59,  ///< q0, q1, q2, q3 (w, x, y, z)
};

/// One raw frame: TYPE and the four words; the checksum is computed.
std::array<std::uint8_t, kFrameSize> make_frame(std::uint8_t type,
                                                std::array<std::int16_t, 4> words) noexcept;

/// Standard gravity, m/s², used to convert g to m/s².
constexpr double kGravity = 9.80665;

/// Parser: a Sample is emitted when a cycle's frame group completes. A cycle is the run of
/// decoded frames with increasing TYPE (the module sends 0x50, 0x51, … 0x59 in order each
/// output period); a frame whose TYPE is not above the previous one starts a new cycle. The
/// highest TYPE of the last complete cycle is learned, so once a cycle has been seen a sample
/// is emitted as soon as that frame arrives (no extra latency); a cycle cut short (a lost
/// frame) is emitted when the next cycle starts, if it has accel and gyro; two short cycles in
/// a row re-learn the last TYPE. A cycle without accel or gyro is dropped and counted
/// ("incomplete_cycles").
std::unique_ptr<Parser> make_parser(const ProtocolOptions& options);
/// Encoder: per sample, an accel frame (with temperature), a gyro frame, a mag frame when the
/// sample has mag, and a quaternion frame when it has device_orientation. Values are clamped
/// to the s16 range.
std::unique_ptr<Encoder> make_encoder(const ProtocolOptions& options);

}  // namespace quatd::drivers::protocols::witmotion
