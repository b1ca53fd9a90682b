// SPDX-License-Identifier: MIT
// Cost of the orientation filter per sample against the bare gyro step it is built on. A
// trial is loaded into memory first, so only the arithmetic is timed; each pass feeds the
// whole trial to a fresh filter (timestamps must increase). scripts/bench-fusion.sh prints
// the ratios.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "bench_log.hpp"
#include "quatd/fusion/filter.hpp"
#include "quatd/fusion/imu_sample.hpp"
#include "quatd/fusion/quaternion.hpp"
#include "quatd/recording/imu_columns.hpp"
#include "quatd/recording/reader.hpp"

namespace {

using quatd::fusion::ImuSample;

const std::vector<ImuSample>& samples() {
  static const std::vector<ImuSample> loaded = [] {
    std::vector<ImuSample> v;
    quatd::recording::Reader r(quatd::bench::bench_log_path());
    const quatd::recording::ImuColumns cols(r.header(), r.path());
    while (const auto* row = r.next()) {
      const auto rec = cols.record(*row);
      v.push_back({quatd::recording::seconds_to_ns(rec.t_s), rec.gyro, rec.accel, rec.mag});
    }
    return v;
  }();
  return loaded;
}

void per_sample(benchmark::State& state, std::size_t n) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  state.counters["ns_per_sample"] =
      benchmark::Counter(static_cast<double>(state.iterations() * n),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel(quatd::bench::bench_log_path());
}

// (a) q = integrate(q, gyro, dt), Δt from the integer timestamps as the filter does.
void BM_GyroIntegration(benchmark::State& state) {
  const auto& s = samples();
  for (auto _ : state) {
    quatd::fusion::Quaternion q;
    std::int64_t last = s.front().t_ns;
    for (const ImuSample& x : s) {
      const double dt = static_cast<double>(x.t_ns - last) * 1e-9;
      last = x.t_ns;
      q = quatd::fusion::integrate(q, x.gyro, dt);
    }
    benchmark::DoNotOptimize(q);
  }
  per_sample(state, s.size());
}
BENCHMARK(BM_GyroIntegration);

/// What a filter run measures.
struct FilterRun {
  bool use_mag = false;
  bool uncertainty = true;          ///< Params::track_uncertainty
  bool online_calibration = false;  ///< Params::mag_calibration
  bool read_each = false;           ///< the orientation read after every sample, not once
};

void run_filter(benchmark::State& state, FilterRun run) {
  const auto& s = samples();
  quatd::fusion::Params p;
  p.use_mag = run.use_mag;
  p.track_uncertainty = run.uncertainty;
  p.mag_calibration = run.online_calibration;
  double sum = 0.0;
  for (auto _ : state) {
    quatd::fusion::Filter f(p);
    for (const ImuSample& x : s) {
      f.update(x);
      if (run.read_each) {
        const quatd::fusion::Quaternion q = f.orientation();
        sum += q.w + q.x + q.y + q.z;
      }
    }
    benchmark::DoNotOptimize(f.orientation());
    benchmark::DoNotOptimize(sum);
  }
  per_sample(state, s.size());
}

// (b) Filter::update, 6D (magnetometer ignored) and 9D.
void BM_Filter6D(benchmark::State& state) {
  run_filter(state, {.use_mag = false});
}
BENCHMARK(BM_Filter6D);

void BM_Filter9D(benchmark::State& state) {
  run_filter(state, {.use_mag = true});
}
BENCHMARK(BM_Filter9D);

// (c) The same without the uncertainty (Params::track_uncertainty off): its cost is the
// difference. Reading it once per sample (what quatctl fuse --uncertainty does) is counted in
// (d).
void BM_Filter6DNoUncertainty(benchmark::State& state) {
  run_filter(state, {.use_mag = false, .uncertainty = false});
}
BENCHMARK(BM_Filter6DNoUncertainty);

void BM_Filter9DNoUncertainty(benchmark::State& state) {
  run_filter(state, {.use_mag = true, .uncertainty = false});
}
BENCHMARK(BM_Filter9DNoUncertainty);

// (c') 9D with the online magnetometer calibration (Params::mag_calibration): its cost is the
// difference to BM_Filter9D.
void BM_Filter9DOnlineCalibration(benchmark::State& state) {
  run_filter(state, {.use_mag = true, .online_calibration = true});
}
BENCHMARK(BM_Filter9DOnlineCalibration);

// (b') The same with the orientation read after every sample, as a publisher or an outside
// harness does: Filter keeps q = q_corr ⊗ q_gyro current at every update, so reading it is a
// copy and these match (b).
void BM_Filter6DReadingOrientation(benchmark::State& state) {
  run_filter(state, {.use_mag = false, .read_each = true});
}
BENCHMARK(BM_Filter6DReadingOrientation);

void BM_Filter9DReadingOrientation(benchmark::State& state) {
  run_filter(state, {.use_mag = true, .read_each = true});
}
BENCHMARK(BM_Filter9DReadingOrientation);

// (d) 9D with Filter::uncertainty() read after every sample, as a publisher would.
void BM_Filter9DReadingUncertainty(benchmark::State& state) {
  const auto& s = samples();
  double sum = 0.0;
  for (auto _ : state) {
    quatd::fusion::Filter f;
    for (const ImuSample& x : s) {
      f.update(x);
      const auto u = f.uncertainty();
      sum += u.tilt_var_rad2 + u.heading_var_rad2;
    }
    benchmark::DoNotOptimize(sum);
  }
  per_sample(state, s.size());
}
BENCHMARK(BM_Filter9DReadingUncertainty);

}  // namespace

BENCHMARK_MAIN();
