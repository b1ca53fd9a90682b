// SPDX-License-Identifier: MIT
// Protocol: what every serial IMU protocol provides — a pure Parser (bytes in, device samples
// and counted rejects out; no port, no clock; docs/contributing.md §5) and an Encoder that produces
// the same bytes a device would send (emulation with `quatctl serve-pty`, round-trip tests).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "quatd/drivers/source.hpp"
#include "quatd/fusion/quaternion.hpp"
#include "quatd/fusion/vec3.hpp"

namespace quatd::drivers::protocols {

/// One IMU reading as the device reported it, already in SI units, before host timestamping.
struct DeviceSample {
  /// The device's own clock at this sample, ns (IMUF t_dev, CSV t_us); nullopt when the
  /// protocol carries no device time (WitMotion), so the host must time it on arrival.
  std::optional<std::int64_t> t_dev_ns;
  fusion::Vec3 gyro;                ///< rad/s
  fusion::Vec3 accel;               ///< m/s², specific force
  std::optional<fusion::Vec3> mag;  ///< µT
  std::optional<double> temp_c;     ///< °C
  /// The device's own orientation estimate when it sends one (WitMotion 0x59), never used by
  /// fusion; kept for comparison and diagnostics.
  std::optional<fusion::Quaternion> device_orientation;
  std::uint32_t flags = 0;  ///< SampleFlag bits the device reported (saturation)
  /// Frames the parser knows were lost just before this sample (sequence gap), 0 otherwise.
  std::uint64_t lost_before = 0;

  friend bool operator==(const DeviceSample&, const DeviceSample&) = default;
};

/// Per-device settings a protocol may need. Unused fields are ignored by protocols that do not
/// need them.
struct ProtocolOptions {
  double accel_range_g = 16.0;     ///< WitMotion: accelerometer full scale, g (±)
  double gyro_range_dps = 2000.0;  ///< WitMotion: gyroscope full scale, °/s (±)
  double mag_ut_per_lsb = 1.0;     ///< WitMotion: magnetometer scale, µT per count (see docs)
  double temp_c_per_lsb = 0.01;    ///< WitMotion: temperature scale, °C per count
  double nominal_rate_hz = 0.0;    ///< encoders: rate announced to the reader (0 = unknown)
  int imuf_batch = 1;              ///< IMUF encoder: samples per BATCH message (1 = SAMPLE)
};

/// A stateful byte-stream parser. Feeding the same bytes in any chunking gives the same
/// samples and the same counters.
class Parser {
 public:
  virtual ~Parser() = default;
  /// Consumes `bytes`, appending every completed sample to `out` in stream order.
  virtual void feed(std::span<const std::uint8_t> bytes, std::vector<DeviceSample>& out) = 0;
  /// Forgets partial input and sequence state (after a reconnect); counters are kept.
  virtual void reset() = 0;
  /// Named reject/event counters (e.g. "bad_checksum", "resync_bytes"), always the same names
  /// in the same order.
  [[nodiscard]] virtual std::vector<Counter> counters() const = 0;
  /// Frames rejected as corrupt (the sum of the counters that mean "a bad frame").
  [[nodiscard]] virtual std::uint64_t bad_frames() const = 0;
  /// Frames known to be lost from sequence gaps (0 for protocols without sequence numbers).
  [[nodiscard]] virtual std::uint64_t lost_frames() const { return 0; }
  /// The sample rate the device announced, Hz, when it announces one.
  [[nodiscard]] virtual std::optional<double> announced_rate_hz() const { return std::nullopt; }
};

/// Produces a device's byte stream.
class Encoder {
 public:
  virtual ~Encoder() = default;
  /// Bytes a device sends before its first sample and again periodically (self-description);
  /// may be empty.
  [[nodiscard]] virtual std::vector<std::uint8_t> describe() = 0;
  /// Appends the bytes of one sample to `out`. `s.t_dev_ns` is the device time (protocols
  /// without device time ignore it).
  virtual void encode(const DeviceSample& s, std::vector<std::uint8_t>& out) = 0;
  /// Appends whatever an encoder still holds back (a partly filled batch); call at the end.
  virtual void flush(std::vector<std::uint8_t>& out) { (void)out; }
};

}  // namespace quatd::drivers::protocols
