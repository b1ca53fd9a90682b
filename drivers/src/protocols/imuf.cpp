// SPDX-License-Identifier: MIT
// IMUF parser and encoder (docs/imuf.md). The parser collects bytes up to each 0x00
// delimiter, so resynchronisation after any corruption is simply "the next frame": there is
// no magic-byte search that could lock onto payload bytes. Checks run in the order of the
// spec: COBS, length, CRC, version, type, then the sequence number.
#include "quatd/drivers/protocols/imuf.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <limits>

namespace quatd::drivers::protocols::imuf {
namespace {

constexpr std::size_t kRecordBase = 24;  // gyro + accel, f32 × 6

class Writer {
 public:
  explicit Writer(std::vector<std::uint8_t>& out) : out_(out) {}
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) {
    for (int i = 0; i < 2; ++i)
      out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i)
      out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i)
      out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void f32(double v) { u32(std::bit_cast<std::uint32_t>(static_cast<float>(v))); }
  void vec(const fusion::Vec3& v) {
    f32(v.x);
    f32(v.y);
    f32(v.z);
  }
  void text(const std::string& s) {
    const std::size_t n = std::min<std::size_t>(s.size(), 255);
    u8(static_cast<std::uint8_t>(n));
    // Byte by byte: g++ 12 at -O3 reports a false -Warray-bounds for vector::insert here.
    for (std::size_t i = 0; i < n; ++i)
      out_.push_back(static_cast<std::uint8_t>(s[i]));
  }

 private:
  std::vector<std::uint8_t>& out_;
};

// Bounds are checked by the caller before reading (lengths are validated per message type).
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> d) : d_(d) {}
  [[nodiscard]] std::size_t left() const { return d_.size() - pos_; }
  std::uint8_t u8() { return d_[pos_++]; }
  std::uint16_t u16() {
    std::uint16_t v = 0;
    for (int i = 0; i < 2; ++i)
      v = static_cast<std::uint16_t>(v | d_[pos_++] << (8 * i));
    return v;
  }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i)
      v |= static_cast<std::uint32_t>(d_[pos_++]) << (8 * i);
    return v;
  }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i)
      v |= static_cast<std::uint64_t>(d_[pos_++]) << (8 * i);
    return v;
  }
  double f32() { return static_cast<double>(std::bit_cast<float>(u32())); }
  fusion::Vec3 vec() {
    const double x = f32();
    const double y = f32();
    const double z = f32();
    return {x, y, z};
  }
  std::string text(std::size_t n) {
    std::string s(reinterpret_cast<const char*>(d_.data() + pos_), n);
    pos_ += n;
    return s;
  }

 private:
  std::span<const std::uint8_t> d_;
  std::size_t pos_ = 0;
};

std::size_t record_size(std::uint8_t flags) {
  return kRecordBase + ((flags & kFlagHasMag) ? 12 : 0) + ((flags & kFlagHasTemp) ? 4 : 0);
}

void write_record(Writer& w, const DeviceSample& s, std::uint8_t flags) {
  w.vec(s.gyro);
  w.vec(s.accel);
  if (flags & kFlagHasMag) w.vec(s.mag.value_or(fusion::Vec3{}));
  if (flags & kFlagHasTemp) w.f32(s.temp_c.value_or(0.0));
}

DeviceSample read_record(Reader& r, std::uint8_t flags) {
  DeviceSample s;
  s.gyro = r.vec();
  s.accel = r.vec();
  if (flags & kFlagHasMag) s.mag = r.vec();
  if (flags & kFlagHasTemp) s.temp_c = r.f32();
  if (flags & kFlagSaturated) s.flags |= kSampleSaturated;
  return s;
}

const std::array<std::uint32_t, 256>& crc_table() {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k)
        c = (c & 1U) ? (c >> 1) ^ 0x82F63B78U : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

class Parser final : public ImufParser {
 public:
  void feed(std::span<const std::uint8_t> bytes, std::vector<DeviceSample>& out) override {
    for (const std::uint8_t b : bytes) {
      if (b != 0x00) {
        if (overflow_) continue;
        if (buf_.size() == kMaxEncodedFrame) {
          // No delimiter where one must have come: drop everything up to the next 0x00.
          ++length_errors_;
          overflow_ = true;
          buf_.clear();
          continue;
        }
        buf_.push_back(b);
        continue;
      }
      if (!overflow_ && !buf_.empty()) handle_encoded(out);
      overflow_ = false;
      buf_.clear();
    }
  }

  void reset() override {
    buf_.clear();
    // After a reconnect the first bytes may be the tail of a frame: skip to the next 0x00
    // without counting it as an error.
    overflow_ = true;
    last_seq_.reset();
    last_t_dev_us_ = 0;
    pending_mag_.reset();
  }

  [[nodiscard]] std::vector<Counter> counters() const override {
    return {{"crc_errors", crc_errors_},
            {"cobs_errors", cobs_errors_},
            {"length_errors", length_errors_},
            {"unknown_version", unknown_version_},
            {"bad_time", bad_time_},
            {"unknown_type", unknown_type_},
            {"duplicates", duplicates_},
            {"device_restarts", device_restarts_},
            {"error_messages", error_messages_},
            // What the device itself reported in its last STATUS message.
            {"device_dropped", status_ ? status_->device_dropped : 0},
            {"device_errors", status_ ? status_->device_errors : 0}};
  }
  [[nodiscard]] std::uint64_t bad_frames() const override {
    return crc_errors_ + cobs_errors_ + length_errors_ + unknown_version_ + bad_time_;
  }
  [[nodiscard]] std::uint64_t lost_frames() const override { return lost_; }
  [[nodiscard]] std::optional<double> announced_rate_hz() const override {
    if (!describe_) return std::nullopt;
    for (const auto& c : describe_->channels) {
      if (c.kind == ChannelKind::kGyro && c.rate_hz > 0.0F) return static_cast<double>(c.rate_hz);
    }
    return std::nullopt;
  }
  [[nodiscard]] const std::optional<Describe>& describe() const override { return describe_; }
  [[nodiscard]] const std::optional<Status>& status() const override { return status_; }
  [[nodiscard]] const std::string& last_error() const override { return last_error_; }

 private:
  void handle_encoded(std::vector<DeviceSample>& out) {
    auto frame = cobs_decode(buf_);
    if (!frame) {
      ++cobs_errors_;
      return;
    }
    const std::vector<std::uint8_t>& f = *frame;
    if (f.size() < kHeaderSize + kCrcSize) {
      ++length_errors_;
      return;
    }
    Reader r(f);
    FrameHeader h;
    h.version = r.u8();
    h.type = r.u8();
    h.flags = r.u8();
    h.seq = r.u16();
    h.t_dev_us = r.u64();
    const std::size_t len = r.u16();
    if (len > kMaxPayload || f.size() != kHeaderSize + len + kCrcSize) {
      ++length_errors_;
      return;
    }
    const std::size_t body = kHeaderSize + len;
    const std::uint32_t crc = static_cast<std::uint32_t>(f[body]) |
                              static_cast<std::uint32_t>(f[body + 1]) << 8 |
                              static_cast<std::uint32_t>(f[body + 2]) << 16 |
                              static_cast<std::uint32_t>(f[body + 3]) << 24;
    if (crc != crc32c(std::span<const std::uint8_t>(f.data(), body))) {
      ++crc_errors_;
      return;
    }
    if (h.version != kVersion) {
      ++unknown_version_;
      return;
    }
    // A device time that does not fit in signed nanoseconds (beyond 292 000 years) cannot be
    // converted; it is a corrupt frame, and letting it through would overflow.
    if (h.t_dev_us > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max() / 1000)) {
      ++bad_time_;
      return;
    }
    const std::uint64_t lost = track_sequence(h);
    if (lost == kDuplicate) return;
    handle_message(h, std::span<const std::uint8_t>(f.data() + kHeaderSize, len), lost, out);
  }

  static constexpr std::uint64_t kDuplicate = ~std::uint64_t{0};

  // Returns the frames lost before this one, or kDuplicate.
  std::uint64_t track_sequence(const FrameHeader& h) {
    std::uint64_t lost = 0;
    if (last_seq_) {
      const auto delta = static_cast<std::uint16_t>(h.seq - *last_seq_);
      if (h.t_dev_us < last_t_dev_us_) {
        ++device_restarts_;  // the device clock went back: a reboot, not a loss
      } else if (delta == 0) {
        ++duplicates_;
        return kDuplicate;
      } else {
        lost = delta - 1U;
      }
    }
    last_seq_ = h.seq;
    last_t_dev_us_ = h.t_dev_us;
    lost_ += lost;
    return lost;
  }

  void handle_message(const FrameHeader& h, std::span<const std::uint8_t> p, std::uint64_t lost,
                      std::vector<DeviceSample>& out) {
    Reader r(p);
    const auto t_ns = static_cast<std::int64_t>(h.t_dev_us) * 1000;
    switch (h.type) {
      case kSample: {
        if (p.size() != record_size(h.flags)) {
          ++length_errors_;
          return;
        }
        DeviceSample s = read_record(r, h.flags);
        s.t_dev_ns = t_ns;
        emit(s, lost, out);
        return;
      }
      case kBatch: {
        if (p.size() < 6) {
          ++length_errors_;
          return;
        }
        const std::size_t n = r.u8();
        r.u8();
        const std::uint32_t dt_us = r.u32();
        if (n == 0 || n > kMaxBatch || p.size() != 6 + n * record_size(h.flags)) {
          ++length_errors_;
          return;
        }
        for (std::size_t i = 0; i < n; ++i) {
          DeviceSample s = read_record(r, h.flags);
          s.t_dev_ns = t_ns - static_cast<std::int64_t>((n - 1 - i) * dt_us) * 1000;
          emit(s, i == 0 ? lost : 0, out);
        }
        return;
      }
      case kMag:
        if (p.size() != 12) {
          ++length_errors_;
          return;
        }
        pending_mag_ = r.vec();
        return;
      case kDescribe: {
        auto d = parse_describe(r);
        if (!d) {
          ++length_errors_;
          return;
        }
        describe_ = std::move(*d);
        return;
      }
      case kStatus:
        if (p.size() < 12) {
          ++length_errors_;
          return;
        }
        status_ = Status{r.u32(), r.u32(), r.u16()};
        return;
      case kError:
        ++error_messages_;
        last_error_ = r.text(p.size());
        return;
      default:
        // Version 1 receivers skip types they do not know (senders may add them).
        ++unknown_type_;
        return;
    }
  }

  static std::optional<Describe> parse_describe(Reader& r) {
    Describe d;
    if (r.left() < 1) return std::nullopt;
    std::size_t n = r.u8();
    if (r.left() < n + 1) return std::nullopt;
    d.device = r.text(n);
    n = r.u8();
    if (r.left() < n + 1) return std::nullopt;
    d.firmware = r.text(n);
    n = r.u8();
    if (r.left() < n * 14) return std::nullopt;
    for (std::size_t i = 0; i < n; ++i) {
      Channel c;
      c.kind = static_cast<ChannelKind>(r.u8());
      r.u8();
      c.range = static_cast<float>(r.f32());
      c.resolution = static_cast<float>(r.f32());
      c.rate_hz = static_cast<float>(r.f32());
      d.channels.push_back(c);
    }
    return d;
  }

  void emit(DeviceSample s, std::uint64_t lost, std::vector<DeviceSample>& out) {
    if (!s.mag && pending_mag_) s.mag = pending_mag_;
    pending_mag_.reset();
    s.lost_before = lost;
    if (lost) s.flags |= kSampleAfterGap;
    out.push_back(s);
  }

  std::vector<std::uint8_t> buf_;
  bool overflow_ = false;
  std::optional<std::uint16_t> last_seq_;
  std::uint64_t last_t_dev_us_ = 0;
  std::optional<fusion::Vec3> pending_mag_;
  std::optional<Describe> describe_;
  std::optional<Status> status_;
  std::string last_error_;
  std::uint64_t crc_errors_ = 0, cobs_errors_ = 0, length_errors_ = 0, unknown_version_ = 0,
                bad_time_ = 0, unknown_type_ = 0, duplicates_ = 0, device_restarts_ = 0,
                error_messages_ = 0, lost_ = 0;
};

std::uint8_t flags_for(const DeviceSample& s) {
  return static_cast<std::uint8_t>((s.mag ? kFlagHasMag : 0) | (s.temp_c ? kFlagHasTemp : 0) |
                                   ((s.flags & kSampleSaturated) ? kFlagSaturated : 0));
}

std::uint64_t to_us(const DeviceSample& s) {
  const std::int64_t t_ns = s.t_dev_ns.value_or(0);
  return t_ns > 0 ? static_cast<std::uint64_t>((t_ns + 500) / 1000) : 0;
}

// One SAMPLE per sample, or BATCH messages of up to `batch` samples. A batch is sent early
// when the next sample's flags differ (flags describe every record of a batch) or when it
// would exceed the payload limit.
class ImufEncoder final : public Encoder {
 public:
  explicit ImufEncoder(const ProtocolOptions& o)
      : rate_hz_(o.nominal_rate_hz),
        batch_(static_cast<std::size_t>(std::clamp(o.imuf_batch, 1, static_cast<int>(kMaxBatch)))) {
  }

  [[nodiscard]] std::vector<std::uint8_t> describe() override {
    Describe d;
    d.device = "quatd emulated IMU";
    d.firmware = "quatctl serve-pty";
    const auto rate = static_cast<float>(rate_hz_);
    d.channels = {{ChannelKind::kGyro, 0.0F, 0.0F, rate},
                  {ChannelKind::kAccel, 0.0F, 0.0F, rate},
                  {ChannelKind::kMag, 0.0F, 0.0F, rate},
                  {ChannelKind::kTemp, 0.0F, 0.0F, rate}};
    FrameHeader h;
    h.type = kDescribe;
    h.seq = seq_++;
    h.t_dev_us = last_t_dev_us_;
    return encode_frame(h, describe_payload(d));
  }

  void encode(const DeviceSample& s, std::vector<std::uint8_t>& out) override {
    const std::uint8_t flags = flags_for(s);
    if (batch_ == 1) {
      emit(kSample, flags, to_us(s), sample_payload(s, flags), out);
      return;
    }
    const std::size_t limit = std::min(batch_, (kMaxPayload - 6) / record_size(flags));
    if (!pending_.empty() && flags_for(pending_.front()) != flags) flush(out);
    pending_.push_back(s);
    if (pending_.size() >= limit) flush(out);
  }

  void flush(std::vector<std::uint8_t>& out) override {
    if (pending_.empty()) return;
    const std::uint64_t first = to_us(pending_.front()), last = to_us(pending_.back());
    const auto n = static_cast<std::uint64_t>(pending_.size());
    const auto dt = static_cast<std::uint32_t>(n > 1 ? (last - first + (n - 1) / 2) / (n - 1) : 0);
    emit(kBatch, flags_for(pending_.front()), last,
         batch_payload(pending_, dt, flags_for(pending_.front())), out);
    pending_.clear();
  }

 private:
  void emit(std::uint8_t type, std::uint8_t flags, std::uint64_t t_us,
            const std::vector<std::uint8_t>& payload, std::vector<std::uint8_t>& out) {
    FrameHeader h;
    h.type = type;
    h.flags = flags;
    h.seq = seq_++;
    h.t_dev_us = t_us;
    last_t_dev_us_ = t_us;
    const auto frame = encode_frame(h, payload);
    out.insert(out.end(), frame.begin(), frame.end());
  }

  double rate_hz_;
  std::size_t batch_;
  std::vector<DeviceSample> pending_;
  std::uint16_t seq_ = 0;
  std::uint64_t last_t_dev_us_ = 0;
};

}  // namespace

std::uint32_t crc32c(std::span<const std::uint8_t> data) noexcept {
  const auto& t = crc_table();
  std::uint32_t c = 0xFFFFFFFFU;
  for (const std::uint8_t b : data)
    c = t[(c ^ b) & 0xFFU] ^ (c >> 8);
  return c ^ 0xFFFFFFFFU;
}

std::vector<std::uint8_t> cobs_encode(std::span<const std::uint8_t> data) {
  std::vector<std::uint8_t> out;
  out.reserve(data.size() + data.size() / 254 + 2);
  std::size_t code_pos = 0;
  out.push_back(0);  // placeholder for the first code byte
  std::uint8_t code = 1;
  const auto start_block = [&] {
    out[code_pos] = code;
    code_pos = out.size();
    out.push_back(0);
    code = 1;
  };
  for (const std::uint8_t b : data) {
    // A full block (254 data bytes) is closed only when more data follows, so that the
    // encoding matches the usual COBS (no empty trailing block).
    if (code == 0xFF) start_block();
    if (b == 0) {
      start_block();
      continue;
    }
    out.push_back(b);
    ++code;
  }
  out[code_pos] = code;
  return out;
}

std::optional<std::vector<std::uint8_t>> cobs_decode(std::span<const std::uint8_t> data) {
  std::vector<std::uint8_t> out;
  out.reserve(data.size());
  std::size_t i = 0;
  while (i < data.size()) {
    const std::uint8_t code = data[i++];
    if (code == 0) return std::nullopt;
    const std::size_t n = code - 1U;
    if (i + n > data.size()) return std::nullopt;
    for (std::size_t k = 0; k < n; ++k) {
      if (data[i + k] == 0) return std::nullopt;
      out.push_back(data[i + k]);
    }
    i += n;
    // A block shorter than 254 bytes stands for "data, then a zero" — except at the very end.
    if (code != 0xFF && i < data.size()) out.push_back(0);
  }
  return out;
}

std::vector<std::uint8_t> encode_frame(const FrameHeader& h,
                                       std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> raw;
  raw.reserve(kHeaderSize + payload.size() + kCrcSize);
  Writer w(raw);
  w.u8(h.version);
  w.u8(h.type);
  w.u8(h.flags);
  w.u16(h.seq);
  w.u64(h.t_dev_us);
  w.u16(static_cast<std::uint16_t>(payload.size()));
  raw.insert(raw.end(), payload.begin(), payload.end());
  w.u32(crc32c(raw));
  auto out = cobs_encode(raw);
  out.push_back(0x00);
  return out;
}

std::vector<std::uint8_t> sample_payload(const DeviceSample& s, std::uint8_t flags) {
  std::vector<std::uint8_t> p;
  Writer w(p);
  write_record(w, s, flags);
  return p;
}

std::vector<std::uint8_t> batch_payload(std::span<const DeviceSample> samples, std::uint32_t dt_us,
                                        std::uint8_t flags) {
  std::vector<std::uint8_t> p;
  Writer w(p);
  w.u8(static_cast<std::uint8_t>(samples.size()));
  w.u8(0);
  w.u32(dt_us);
  for (const auto& s : samples)
    write_record(w, s, flags);
  return p;
}

std::vector<std::uint8_t> mag_payload(const fusion::Vec3& mag_ut) {
  std::vector<std::uint8_t> p;
  Writer w(p);
  w.vec(mag_ut);
  return p;
}

std::vector<std::uint8_t> describe_payload(const Describe& d) {
  std::vector<std::uint8_t> p;
  Writer w(p);
  w.text(d.device);
  w.text(d.firmware);
  w.u8(static_cast<std::uint8_t>(d.channels.size()));
  for (const auto& c : d.channels) {
    w.u8(static_cast<std::uint8_t>(c.kind));
    w.u8(0);
    w.f32(c.range);
    w.f32(c.resolution);
    w.f32(c.rate_hz);
  }
  return p;
}

std::vector<std::uint8_t> status_payload(const Status& s) {
  std::vector<std::uint8_t> p;
  Writer w(p);
  w.u32(s.device_dropped);
  w.u32(s.device_errors);
  w.u16(s.status_bits);
  w.u16(0);
  return p;
}

std::unique_ptr<ImufParser> make_imuf_parser() {
  return std::make_unique<Parser>();
}
std::unique_ptr<protocols::Parser> make_parser(const ProtocolOptions&) {
  return make_imuf_parser();
}
std::unique_ptr<Encoder> make_encoder(const ProtocolOptions& options) {
  return std::make_unique<ImufEncoder>(options);
}

}  // namespace quatd::drivers::protocols::imuf
