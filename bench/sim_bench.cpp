// SPDX-License-Identifier: MIT
// Samples per second: the generator per motion profile (default noise, with magnetometer),
// and a replay of a log at speed 0 through ReplaySource (reading, parsing, pacing).
#include <benchmark/benchmark.h>

#include <vector>

#include "bench_log.hpp"
#include "quatd/drivers/clock.hpp"
#include "quatd/sim/generator.hpp"
#include "quatd/sim/replay_source.hpp"

namespace {

using quatd::sim::Generator;
using quatd::sim::Motion;
using quatd::sim::SimConfig;

void BM_Generate(benchmark::State& state) {
  SimConfig c;
  c.motion = static_cast<Motion>(state.range(0));
  c.duration_s = 100.0;
  c.rate_hz = 100.0;
  std::int64_t samples = 0;
  for (auto _ : state) {
    Generator g(c);
    while (auto s = g.next()) {
      benchmark::DoNotOptimize(s->sample.gyro.x);
      ++samples;
    }
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.SetLabel(std::string(quatd::sim::to_string(c.motion)));
}
BENCHMARK(BM_Generate)
    ->DenseRange(static_cast<int>(Motion::kStatic), static_cast<int>(Motion::kVehicle))
    ->Unit(benchmark::kMillisecond);

void BM_ReplayMaxSpeed(benchmark::State& state) {
  const std::string path = quatd::bench::bench_log_path();
  quatd::drivers::ManualClock clock;
  quatd::sim::PacingOptions o;
  o.speed = 0.0;
  std::int64_t samples = 0;
  std::vector<quatd::drivers::Sample> out;
  out.reserve(o.max_batch);
  for (auto _ : state) {
    quatd::sim::ReplaySource src(path, o, clock);
    while (src.step(clock.now_ns(), out)) {
      samples += static_cast<std::int64_t>(out.size());
      benchmark::DoNotOptimize(out.data());
      out.clear();
    }
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(samples), benchmark::Counter::kIsRate);
  state.SetLabel(path);
}
BENCHMARK(BM_ReplayMaxSpeed)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
