// SPDX-License-Identifier: MIT
// Fuzzes the IMUF parser three ways. Any bytes: the same samples and counters in any chunking.
// An encode→parse round trip: the input also describes samples (float fields, a time step), which
// the encoder writes and a fresh parser must return exactly (at float resolution, NaN staying
// NaN). And the input cut into frames with a valid CRC, so the payload decoders are reached.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "fuzz_check.hpp"
#include "quatd/drivers/protocols/imuf.hpp"

namespace {

using quatd::drivers::protocols::DeviceSample;

// Reads consecutive fields from the fuzz input, zero once it runs out.
class Fields {
 public:
  explicit Fields(std::span<const std::uint8_t> d) : d_(d) {}
  [[nodiscard]] bool empty() const { return pos_ >= d_.size(); }
  template <class T>
  T next() {
    unsigned char b[sizeof(T)] = {};
    for (auto& c : b)
      c = pos_ < d_.size() ? d_[pos_++] : 0;
    T v;
    std::memcpy(&v, b, sizeof v);
    return v;
  }
  double f32() { return static_cast<double>(next<float>()); }

 private:
  std::span<const std::uint8_t> d_;
  std::size_t pos_ = 0;
};

void round_trip(std::span<const std::uint8_t> data) {
  using namespace quatd;
  Fields f(data);
  auto enc = drivers::protocols::imuf::make_encoder({});
  std::vector<std::uint8_t> bytes = enc->describe();
  std::vector<DeviceSample> in;
  std::int64_t t_us = 1;
  while (!f.empty() && in.size() < 64) {
    const auto shape = f.next<std::uint8_t>();
    t_us += 1 + f.next<std::uint16_t>();  // strictly increasing, as a device sends them
    DeviceSample s;
    s.t_dev_ns = t_us * 1000;
    s.gyro = {f.f32(), f.f32(), f.f32()};
    s.accel = {f.f32(), f.f32(), f.f32()};
    if (shape & 1) s.mag = fusion::Vec3{f.f32(), f.f32(), f.f32()};
    if (shape & 2) s.temp_c = f.f32();
    if (shape & 4) s.flags = drivers::kSampleSaturated;
    in.push_back(s);
    enc->encode(s, bytes);
  }
  auto parser = drivers::protocols::imuf::make_parser({});
  std::vector<DeviceSample> out;
  parser->feed(bytes, out);
  fuzz::require(out.size() == in.size(), "IMUF round trip lost or added samples");
  fuzz::require(parser->bad_frames() == 0 && parser->lost_frames() == 0,
                "IMUF round trip counted bad or lost frames");
  for (std::size_t i = 0; i < in.size(); ++i)
    fuzz::require(fuzz::same(in[i], out[i]), "IMUF round trip changed a sample");
}

// Frames with a valid CRC built from the input (header fields, then the payload), so that the
// payload decoders are reached by every input rather than only by the rare one with a right CRC.
void valid_crc_frames(std::span<const std::uint8_t> data) {
  using namespace quatd;
  namespace imuf = drivers::protocols::imuf;
  Fields f(data);
  std::vector<std::uint8_t> bytes;
  std::size_t pos = 0;
  while (pos + 14 <= data.size()) {
    imuf::FrameHeader h;
    h.version = (f.next<std::uint8_t>() & 0x80) ? 2 : imuf::kVersion;
    h.type = f.next<std::uint8_t>();
    h.flags = f.next<std::uint8_t>();
    h.seq = f.next<std::uint16_t>();
    h.t_dev_us = f.next<std::uint64_t>();
    const std::size_t len = std::min<std::size_t>(f.next<std::uint8_t>(), data.size() - pos - 14);
    std::vector<std::uint8_t> payload;
    for (std::size_t i = 0; i < len; ++i)
      payload.push_back(f.next<std::uint8_t>());
    pos += 14 + len;
    const auto frame = imuf::encode_frame(h, payload);
    bytes.insert(bytes.end(), frame.begin(), frame.end());
  }
  auto parser = imuf::make_parser({});
  std::vector<DeviceSample> out;
  parser->feed(bytes, out);
  fuzz::require(parser->counters().size() == imuf::make_parser({})->counters().size(),
                "IMUF counters changed shape");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quatd;
  const auto make = [] { return drivers::protocols::imuf::make_parser({}); };
  fuzz::parse_two_ways(make, std::span(data, size));
  round_trip(std::span(data, size));
  valid_crc_frames(std::span(data, size));
  return 0;
}
