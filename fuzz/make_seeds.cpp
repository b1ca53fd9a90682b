// SPDX-License-Identifier: MIT
// Writes the seed corpora of the protocol fuzz targets with the project's own encoders, so the
// seeds are exactly what a device (or `quatctl serve-pty`) sends: valid streams plus edge cases
// (truncated, corrupted, saturated, batch, status, error). Usage: make_fuzz_seeds CORPUS_DIR
// (writes CORPUS_DIR/{witmotion,imuf,imu_csv}/*).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "quatd/drivers/protocols/imu_csv.hpp"
#include "quatd/drivers/protocols/imuf.hpp"
#include "quatd/drivers/protocols/witmotion.hpp"

namespace {

using quatd::drivers::protocols::DeviceSample;
using Bytes = std::vector<std::uint8_t>;
namespace fs = std::filesystem;

DeviceSample sample(int i, bool mag, bool temp) {
  DeviceSample s;
  const double t = i * 0.01;
  s.t_dev_ns = 1'000'000 + static_cast<std::int64_t>(i) * 10'000'000;
  s.gyro = {0.1 * std::sin(t), -0.2 * std::cos(t), 0.05};
  s.accel = {0.3, -0.1, 9.80665};
  if (mag) s.mag = quatd::fusion::Vec3{20.5, -3.25, -42.0};
  if (temp) s.temp_c = 24.5;
  return s;
}

void write(const fs::path& p, const Bytes& b) {
  std::ofstream(p, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

Bytes stream(quatd::drivers::protocols::Encoder& enc, int n, bool mag, bool temp,
             bool describe = true) {
  Bytes b = describe ? enc.describe() : Bytes{};
  for (int i = 0; i < n; ++i)
    enc.encode(sample(i, mag, temp), b);
  return b;
}

template <class Make>
void protocol_seeds(const fs::path& dir, Make make_encoder) {
  fs::create_directories(dir);
  quatd::drivers::protocols::ProtocolOptions o;
  o.nominal_rate_hz = 100.0;
  write(dir / "plain.bin", stream(*make_encoder(o), 8, false, false));
  write(dir / "mag_temp.bin", stream(*make_encoder(o), 8, true, true));
  Bytes one = stream(*make_encoder(o), 1, true, true, false);
  write(dir / "one.bin", one);
  Bytes cut = stream(*make_encoder(o), 4, true, false);
  write(dir / "truncated.bin", Bytes(cut.begin(), cut.begin() + static_cast<long>(cut.size() / 2)));
  Bytes bad = stream(*make_encoder(o), 4, false, true);
  bad[bad.size() / 2] ^= 0x5A;
  write(dir / "corrupted.bin", bad);
  auto enc = make_encoder(o);
  Bytes sat;
  DeviceSample s = sample(0, false, false);
  s.gyro = {1e9, -1e9, 34.9};
  s.accel = {1e9, -156.9, 0.0};
  s.flags = quatd::drivers::kSampleSaturated;
  enc->encode(s, sat);
  write(dir / "saturated.bin", sat);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path root = argv[1];
  namespace p = quatd::drivers::protocols;
  protocol_seeds(root / "witmotion", p::witmotion::make_encoder);
  protocol_seeds(root / "imuf", p::imuf::make_encoder);
  protocol_seeds(root / "imu_csv", p::imu_csv::make_encoder);

  // IMUF messages the sample encoder never sends.
  namespace imuf = p::imuf;
  std::vector<DeviceSample> batch;
  for (int i = 0; i < 5; ++i)
    batch.push_back(sample(i, false, true));
  imuf::FrameHeader h;
  h.type = imuf::kBatch;
  h.flags = imuf::kFlagHasTemp;
  h.seq = 7;
  h.t_dev_us = 5'000'000;
  write(root / "imuf" / "batch.bin",
        imuf::encode_frame(h, imuf::batch_payload(batch, 2500, h.flags)));
  h = {};
  h.type = imuf::kStatus;
  h.t_dev_us = 6'000'000;
  write(root / "imuf" / "status.bin", imuf::encode_frame(h, imuf::status_payload({3, 1, 1})));
  h.type = imuf::kMag;
  Bytes mag_then_sample = imuf::encode_frame(h, imuf::mag_payload({1.0, 2.0, 3.0}));
  auto enc = imuf::make_encoder({});
  enc->encode(sample(1, false, false), mag_then_sample);
  write(root / "imuf" / "mag_message.bin", mag_then_sample);
  h.type = imuf::kError;
  const std::string msg = "sensor timeout";
  write(root / "imuf" / "error.bin", imuf::encode_frame(h, Bytes(msg.begin(), msg.end())));
  return 0;
}
