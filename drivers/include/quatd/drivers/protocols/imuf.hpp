// SPDX-License-Identifier: MIT
// IMUF: quatd's framed binary protocol for microcontroller firmware (docs/imuf.md is the
// specification). COBS-stuffed frames delimited by 0x00; each frame carries a version, a
// message type, flags, a 16-bit sequence number, the device time in µs and a CRC-32C.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "quatd/drivers/protocols/protocol.hpp"

namespace quatd::drivers::protocols::imuf {

constexpr std::uint8_t kVersion = 1;
constexpr std::size_t kHeaderSize = 15;    ///< version..len, bytes
constexpr std::size_t kCrcSize = 4;        ///< CRC-32C after the payload
constexpr std::size_t kMaxPayload = 1024;  ///< bytes; a larger len is a length error
constexpr std::size_t kMaxFrame = kHeaderSize + kMaxPayload + kCrcSize;
/// COBS adds one byte per 254 (rounded up) plus the leading code byte.
constexpr std::size_t kMaxEncodedFrame = kMaxFrame + kMaxFrame / 254 + 1;
constexpr std::size_t kMaxBatch = 64;  ///< samples in one BATCH message

enum MessageType : std::uint8_t {
  kDescribe = 0x00,
  kSample = 0x01,
  kBatch = 0x02,
  kMag = 0x03,
  kStatus = 0x10,
  kError = 0x7F,
};

enum Flag : std::uint8_t {
  kFlagHasMag = 1u << 0,     ///< SAMPLE/BATCH records carry mag
  kFlagHasTemp = 1u << 1,    ///< SAMPLE/BATCH records carry temperature
  kFlagSaturated = 1u << 2,  ///< a channel of this message reached the end of its range
};

enum class ChannelKind : std::uint8_t { kGyro = 1, kAccel = 2, kMag = 3, kTemp = 4 };

/// One DESCRIBE channel entry: full scale, resolution and rate, all in the channel's SI unit
/// (rad/s, m/s², µT, °C); 0 means "not stated".
struct Channel {
  ChannelKind kind = ChannelKind::kGyro;
  float range = 0.0F;       ///< ± full scale
  float resolution = 0.0F;  ///< one LSB of the sensor
  float rate_hz = 0.0F;     ///< nominal output data rate, Hz
  friend bool operator==(const Channel&, const Channel&) = default;
};

struct Describe {
  std::string device;    ///< ≤ 255 bytes UTF-8, e.g. "imu-board rev B"
  std::string firmware;  ///< ≤ 255 bytes UTF-8
  std::vector<Channel> channels;
  friend bool operator==(const Describe&, const Describe&) = default;
};

struct Status {
  std::uint32_t device_dropped = 0;  ///< cumulative samples the device could not send
  std::uint32_t device_errors = 0;   ///< cumulative sensor read failures on the device
  std::uint16_t status_bits = 0;     ///< bit0 sensor fault
  friend bool operator==(const Status&, const Status&) = default;
};

/// The fields before the payload.
struct FrameHeader {
  std::uint8_t version = kVersion;
  std::uint8_t type = kSample;
  std::uint8_t flags = 0;
  std::uint16_t seq = 0;
  std::uint64_t t_dev_us = 0;  ///< device monotonic time, µs
};

/// CRC-32C (Castagnoli): reflected polynomial 0x82F63B78, init and final XOR 0xFFFFFFFF;
/// crc32c("123456789") == 0xE3069283.
std::uint32_t crc32c(std::span<const std::uint8_t> data) noexcept;
/// COBS encoding of `data` (no trailing delimiter). The result contains no 0x00.
std::vector<std::uint8_t> cobs_encode(std::span<const std::uint8_t> data);
/// COBS decoding of one frame without its delimiter; nullopt when it is not valid COBS
/// (a 0x00 inside, or a code byte pointing past the end).
std::optional<std::vector<std::uint8_t>> cobs_decode(std::span<const std::uint8_t> data);

/// A complete frame on the wire: COBS(header ‖ payload ‖ CRC) followed by 0x00.
std::vector<std::uint8_t> encode_frame(const FrameHeader& h, std::span<const std::uint8_t> payload);

/// Payload builders (little-endian, docs/imuf.md §4).
std::vector<std::uint8_t> sample_payload(const DeviceSample& s, std::uint8_t flags);
std::vector<std::uint8_t> batch_payload(std::span<const DeviceSample> samples, std::uint32_t dt_us,
                                        std::uint8_t flags);
std::vector<std::uint8_t> mag_payload(const fusion::Vec3& mag_ut);
std::vector<std::uint8_t> describe_payload(const Describe& d);
std::vector<std::uint8_t> status_payload(const Status& s);

/// The IMUF parser with access to what the device said about itself.
class ImufParser : public Parser {
 public:
  [[nodiscard]] virtual const std::optional<Describe>& describe() const = 0;
  [[nodiscard]] virtual const std::optional<Status>& status() const = 0;
  /// The text of the last ERROR message, empty when none came.
  [[nodiscard]] virtual const std::string& last_error() const = 0;
};

std::unique_ptr<ImufParser> make_imuf_parser();
/// Encoder: one SAMPLE message per sample (mag and temperature inline when present), or BATCH
/// messages of `imuf_batch` samples (the record spacing is the batch's mean spacing); sequence
/// numbers from 0; describe() returns a DESCRIBE frame with the nominal rate from the options.
std::unique_ptr<Encoder> make_encoder(const ProtocolOptions& options);
std::unique_ptr<Parser> make_parser(const ProtocolOptions& options);

}  // namespace quatd::drivers::protocols::imuf
