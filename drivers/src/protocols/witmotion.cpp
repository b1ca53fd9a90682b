// SPDX-License-Identifier: MIT
// WitMotion 0x55 parser and encoder. The lexer is the SDK's: look for 0x55, check the 8-bit
// sum, drop one byte and retry on failure. Frames are grouped into cycles (see witmotion.hpp)
// because one reading is spread over several frames.
#include "quatd/drivers/protocols/witmotion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace quatd::drivers::protocols::witmotion {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kFullScaleCounts = 32768.0;

std::int16_t word(const std::uint8_t* f, int i) {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(f[2 + 2 * i]) |
                                   static_cast<std::uint16_t>(f[3 + 2 * i] << 8));
}

std::int16_t to_counts(double v) {
  const double r = std::round(v);
  return static_cast<std::int16_t>(std::clamp(r, -32768.0, 32767.0));
}

struct Scales {
  double accel_per_lsb;  // m/s² per count
  double gyro_per_lsb;   // rad/s per count
  double mag_per_lsb;    // µT per count
  double temp_per_lsb;   // °C per count

  explicit Scales(const ProtocolOptions& o)
      : accel_per_lsb(o.accel_range_g * kGravity / kFullScaleCounts),
        gyro_per_lsb(o.gyro_range_dps * kDegToRad / kFullScaleCounts),
        mag_per_lsb(o.mag_ut_per_lsb),
        temp_per_lsb(o.temp_c_per_lsb) {}
};

class WitmotionParser final : public Parser {
 public:
  explicit WitmotionParser(const ProtocolOptions& o) : scales_(o) {}

  void feed(std::span<const std::uint8_t> bytes, std::vector<DeviceSample>& out) override {
    for (const std::uint8_t b : bytes) {
      buf_[len_++] = b;
      if (len_ == 1 && b != kHeader) {
        len_ = 0;
        ++resync_bytes_;
        continue;
      }
      if (len_ < kFrameSize) continue;
      std::uint8_t sum = 0;
      for (std::size_t i = 0; i + 1 < kFrameSize; ++i)
        sum = static_cast<std::uint8_t>(sum + buf_[i]);
      if (sum != buf_[kFrameSize - 1]) {
        ++bad_checksum_;
        drop_one_byte(out);
        continue;
      }
      handle_frame(out);
      len_ = 0;
    }
  }

  void reset() override {
    len_ = 0;
    cycle_ = Cycle{};
    learned_last_type_ = 0;
    short_cycles_ = 0;
  }

  [[nodiscard]] std::vector<Counter> counters() const override {
    return {{"bad_checksum", bad_checksum_},
            {"unknown_type", unknown_type_},
            {"resync_bytes", resync_bytes_},
            {"skipped_frames", skipped_frames_},
            {"incomplete_cycles", incomplete_cycles_}};
  }
  [[nodiscard]] std::uint64_t bad_frames() const override { return bad_checksum_ + unknown_type_; }

 private:
  struct Cycle {
    std::uint8_t last_type = 0;  // highest decoded TYPE so far, 0 = empty
    bool emitted = false;
    bool has_accel = false;
    bool has_gyro = false;
    DeviceSample sample;
  };

  // A checksum failure may mean the 0x55 was a data byte: rescan the 10 bytes after it.
  void drop_one_byte(std::vector<DeviceSample>& out) {
    std::array<std::uint8_t, kFrameSize> rest{};
    const std::size_t n = len_ - 1;
    std::copy(buf_.begin() + 1, buf_.begin() + static_cast<std::ptrdiff_t>(len_), rest.begin());
    len_ = 0;
    ++resync_bytes_;
    feed(std::span<const std::uint8_t>(rest.data(), n), out);
  }

  void handle_frame(std::vector<DeviceSample>& out) {
    const std::uint8_t type = buf_[1];
    const bool decoded = type == kTime || type == kAccel || type == kGyro || type == kAngle ||
                         type == kMag || type == kQuaternion;
    if (!decoded) {
      // 0x55..0x5F are defined (port status, pressure, GPS, register replies) but carry nothing
      // fusion uses; anything else cannot come from a module and means a false sync.
      if (type >= 0x50 && type <= 0x5F) {
        ++skipped_frames_;
      } else {
        ++unknown_type_;
      }
      return;
    }
    if (cycle_.last_type != 0 && type <= cycle_.last_type) finish_cycle(out);
    const std::uint8_t* f = buf_.data();
    DeviceSample& s = cycle_.sample;
    switch (type) {
      case kAccel:
        s.accel = {word(f, 0) * scales_.accel_per_lsb, word(f, 1) * scales_.accel_per_lsb,
                   word(f, 2) * scales_.accel_per_lsb};
        s.temp_c = word(f, 3) * scales_.temp_per_lsb;
        cycle_.has_accel = true;
        break;
      case kGyro:
        s.gyro = {word(f, 0) * scales_.gyro_per_lsb, word(f, 1) * scales_.gyro_per_lsb,
                  word(f, 2) * scales_.gyro_per_lsb};
        cycle_.has_gyro = true;
        break;
      case kMag:
        s.mag = fusion::Vec3{word(f, 0) * scales_.mag_per_lsb, word(f, 1) * scales_.mag_per_lsb,
                             word(f, 2) * scales_.mag_per_lsb};
        break;
      case kQuaternion:
        s.device_orientation =
            fusion::Quaternion{word(f, 0) / kFullScaleCounts, word(f, 1) / kFullScaleCounts,
                               word(f, 2) / kFullScaleCounts, word(f, 3) / kFullScaleCounts};
        break;
      default:  // time and angle: validated, not used (the RTC has 1 ms resolution)
        break;
    }
    cycle_.last_type = type;
    if (!cycle_.emitted && type == learned_last_type_ && cycle_.has_accel && cycle_.has_gyro) {
      out.push_back(s);
      cycle_.emitted = true;
    }
  }

  void finish_cycle(std::vector<DeviceSample>& out) {
    if (!cycle_.emitted) {
      if (cycle_.has_accel && cycle_.has_gyro) {
        out.push_back(cycle_.sample);
      } else {
        ++incomplete_cycles_;
      }
    }
    // A cycle that ended early usually lost its last frame; only a second short cycle in a
    // row means the module's output set really changed.
    if (cycle_.last_type >= learned_last_type_ || ++short_cycles_ >= 2) {
      learned_last_type_ = cycle_.last_type;
      short_cycles_ = 0;
    }
    cycle_ = Cycle{};
  }

  Scales scales_;
  std::array<std::uint8_t, kFrameSize> buf_{};
  std::size_t len_ = 0;
  Cycle cycle_;
  std::uint8_t learned_last_type_ = 0;  // 0 = not learned yet
  int short_cycles_ = 0;
  std::uint64_t bad_checksum_ = 0;
  std::uint64_t unknown_type_ = 0;
  std::uint64_t resync_bytes_ = 0;
  std::uint64_t skipped_frames_ = 0;
  std::uint64_t incomplete_cycles_ = 0;
};

class WitmotionEncoder final : public Encoder {
 public:
  explicit WitmotionEncoder(const ProtocolOptions& o) : scales_(o) {}

  [[nodiscard]] std::vector<std::uint8_t> describe() override { return {}; }

  void encode(const DeviceSample& s, std::vector<std::uint8_t>& out) override {
    const auto put = [&out](const std::array<std::uint8_t, kFrameSize>& f) {
      out.insert(out.end(), f.begin(), f.end());
    };
    const double a = scales_.accel_per_lsb, g = scales_.gyro_per_lsb;
    put(make_frame(kAccel,
                   {to_counts(s.accel.x / a), to_counts(s.accel.y / a), to_counts(s.accel.z / a),
                    to_counts(s.temp_c.value_or(0.0) / scales_.temp_per_lsb)}));
    put(make_frame(kGyro,
                   {to_counts(s.gyro.x / g), to_counts(s.gyro.y / g), to_counts(s.gyro.z / g), 0}));
    if (s.mag) {
      const double m = scales_.mag_per_lsb;
      put(make_frame(
          kMag, {to_counts(s.mag->x / m), to_counts(s.mag->y / m), to_counts(s.mag->z / m), 0}));
    }
    if (s.device_orientation) {
      const auto& q = *s.device_orientation;
      put(make_frame(kQuaternion,
                     {to_counts(q.w * kFullScaleCounts), to_counts(q.x * kFullScaleCounts),
                      to_counts(q.y * kFullScaleCounts), to_counts(q.z * kFullScaleCounts)}));
    }
  }

 private:
  Scales scales_;
};

}  // namespace

std::array<std::uint8_t, kFrameSize> make_frame(std::uint8_t type,
                                                std::array<std::int16_t, 4> words) noexcept {
  std::array<std::uint8_t, kFrameSize> f{};
  f[0] = kHeader;
  f[1] = type;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto u = static_cast<std::uint16_t>(words[i]);
    f[2 + 2 * i] = static_cast<std::uint8_t>(u & 0xFF);
    f[3 + 2 * i] = static_cast<std::uint8_t>(u >> 8);
  }
  std::uint8_t sum = 0;
  for (std::size_t i = 0; i + 1 < kFrameSize; ++i)
    sum = static_cast<std::uint8_t>(sum + f[i]);
  f[kFrameSize - 1] = sum;
  return f;
}

std::unique_ptr<Parser> make_parser(const ProtocolOptions& options) {
  return std::make_unique<WitmotionParser>(options);
}
std::unique_ptr<Encoder> make_encoder(const ProtocolOptions& options) {
  return std::make_unique<WitmotionEncoder>(options);
}

}  // namespace quatd::drivers::protocols::witmotion
