// SPDX-License-Identifier: MIT
// Every protocol parser against noise and random corruption of a valid stream: it must never
// crash or stall, must recover, and (IMUF, whose CRC-32C makes a false accept practically
// impossible) must emit only samples that were sent, in order.
#include <gtest/gtest.h>

#include <random>

#include "parse_harness.hpp"
#include "quatd/drivers/protocols/protocol_table.hpp"

namespace quatd::drivers::protocols {
namespace {

using testing::Bytes;

std::vector<DeviceSample> motion(int n) {
  std::vector<DeviceSample> v;
  for (int i = 0; i < n; ++i) {
    DeviceSample s;
    s.t_dev_ns = 1'000'000'000 + i * 5'000'000LL;
    s.gyro = {0.01 * i, -0.5 + 0.001 * i, 1.25};
    s.accel = {0.2, -0.1 * (i % 7), 9.80665};
    s.mag = fusion::Vec3{20.0, -5.0 + 0.01 * i, -40.0};
    v.push_back(s);
  }
  return v;
}

Bytes encode(const ProtocolInfo& p, const std::vector<DeviceSample>& v) {
  ProtocolOptions o;
  o.mag_ut_per_lsb = 0.01;
  auto enc = p.make_encoder(o);
  Bytes b = enc->describe();
  for (const auto& s : v)
    enc->encode(s, b);
  return b;
}

TEST(ParserRobustness, RecoversAfterRandomNoise) {
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> byte(0, 255);
  for (const auto& p : protocol_table()) {
    Bytes b;
    for (int i = 0; i < 100'000; ++i)
      b.push_back(static_cast<std::uint8_t>(byte(rng)));
    // Senders resynchronise readers with their frame delimiter.
    b.push_back(0x00);
    b.push_back('\n');
    const auto sent = motion(50);
    const Bytes valid = encode(p, sent);
    b.insert(b.end(), valid.begin(), valid.end());
    auto parser = p.make_parser({.mag_ut_per_lsb = 0.01});
    const auto r = testing::parse(*parser, b, 0);
    ASSERT_GE(r.samples.size(), 48u) << p.name;
    EXPECT_NEAR(r.samples.back().accel.z, 9.80665, 3e-3) << p.name;
    EXPECT_NEAR(r.samples.back().gyro.x, 0.49, 1e-3) << p.name;
    EXPECT_GT(r.bad_frames, 0u) << p.name;
  }
}

TEST(ParserRobustness, SurvivesRandomByteCorruption) {
  for (const auto& p : protocol_table()) {
    const auto sent = motion(2000);
    Bytes b = encode(p, sent);
    std::mt19937 rng(7);
    std::uniform_int_distribution<std::size_t> where(0, b.size() - 1);
    std::uniform_int_distribution<int> bit(0, 7);
    for (std::size_t k = 0; k < b.size() / 1000; ++k)
      b[where(rng)] ^= static_cast<std::uint8_t>(1 << bit(rng));
    auto parser = p.make_parser({.mag_ut_per_lsb = 0.01});
    const auto r = testing::parse(*parser, b, 0, 3);
    EXPECT_GE(r.samples.size(), sent.size() * 7 / 10) << p.name;
    EXPECT_LE(r.samples.size(), sent.size()) << p.name;
    EXPECT_GT(r.bad_frames, 0u) << p.name;
    if (p.name != "imuf") continue;
    std::size_t j = 0;
    for (const auto& got : r.samples) {
      while (j < sent.size() && sent[j].t_dev_ns != got.t_dev_ns)
        ++j;
      ASSERT_LT(j, sent.size()) << "a sample that was never sent, or out of order";
      EXPECT_EQ(got.accel.y, static_cast<double>(static_cast<float>(sent[j].accel.y)));
    }
  }
}

}  // namespace
}  // namespace quatd::drivers::protocols
