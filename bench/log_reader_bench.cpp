// SPDX-License-Identifier: MIT
// Rows per second for reading a log: the raw reader (every numeric cell parsed), and the
// typed ImuRecord view on top of it.
#include <benchmark/benchmark.h>

#include "bench_log.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"

namespace {

using quatd::recording::ImuColumns;
using quatd::recording::Reader;

void BM_ReadLogRows(benchmark::State& state) {
  const std::string path = quatd::bench::bench_log_path();
  std::int64_t rows = 0;
  for (auto _ : state) {
    Reader r(path);
    while (const auto* row = r.next()) {
      benchmark::DoNotOptimize(row->value(1));
      ++rows;
    }
  }
  state.counters["rows_per_s"] =
      benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsRate);
  state.SetLabel(path);
}
BENCHMARK(BM_ReadLogRows)->Unit(benchmark::kMillisecond);

void BM_ReadImuRecords(benchmark::State& state) {
  const std::string path = quatd::bench::bench_log_path();
  std::int64_t rows = 0;
  for (auto _ : state) {
    Reader r(path);
    const ImuColumns cols(r.header(), r.path());
    while (const auto* row = r.next()) {
      const auto rec = cols.record(*row);
      benchmark::DoNotOptimize(rec.gyro.x);
      ++rows;
    }
  }
  state.counters["rows_per_s"] =
      benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ReadImuRecords)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
