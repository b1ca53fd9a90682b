// SPDX-License-Identifier: MIT
// Parser throughput of every serial protocol on the samples of the bench log, encoded once
// and fed in 4 KiB chunks (the serial source's read size). Reports bytes/s and samples/s.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "bench_log.hpp"
#include "quatd/drivers/protocols/protocol_table.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"

namespace {

using quatd::drivers::protocols::DeviceSample;

std::vector<DeviceSample> load() {
  quatd::recording::Reader reader(quatd::bench::bench_log_path());
  const quatd::recording::ImuColumns cols(reader.header(), reader.path());
  std::vector<DeviceSample> v;
  while (const auto* row = reader.next()) {
    const auto r = cols.record(*row);
    DeviceSample s;
    s.t_dev_ns = quatd::recording::seconds_to_ns(r.t_s);
    s.gyro = r.gyro;
    s.accel = r.accel;
    s.mag = r.mag;
    v.push_back(s);
  }
  return v;
}

void parse(benchmark::State& state, const char* name) {
  const auto* proto = quatd::drivers::protocols::find_protocol(name);
  quatd::drivers::protocols::ProtocolOptions o;
  o.mag_ut_per_lsb = 0.01;
  static const std::vector<DeviceSample> samples = load();
  auto enc = proto->make_encoder(o);
  std::vector<std::uint8_t> bytes = enc->describe();
  for (const auto& s : samples)
    enc->encode(s, bytes);
  std::vector<DeviceSample> out;
  out.reserve(samples.size());
  for (auto _ : state) {
    auto parser = proto->make_parser(o);
    out.clear();
    for (std::size_t i = 0; i < bytes.size(); i += 4096) {
      const std::size_t n = std::min<std::size_t>(4096, bytes.size() - i);
      parser->feed(std::span<const std::uint8_t>(bytes.data() + i, n), out);
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * out.size()));
}

BENCHMARK_CAPTURE(parse, witmotion, "witmotion")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(parse, imuf, "imuf")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(parse, csv, "csv")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
