// SPDX-License-Identifier: MIT
// The shared-memory ring's own cost (client/shm_ring.hpp): what the daemon pays per record to
// write a 56-byte quaternion frame into its slot, with and without the FUTEX_WAKE that follows
// each batch (no reader waiting, as when readers poll; one blocked reader is measured by
// daemon_latency_bench --shm), and what a reader pays to copy one out.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdint>
#include <vector>

#include "quatd/client/binary_frame.hpp"
#include "quatd/client/shm_ring.hpp"

namespace {

std::vector<std::uint8_t> quaternion_frame(std::uint64_t seq) {
  quatd::client::Frame f;
  f.seq = seq;
  f.values = {1.0, 0.0, 0.0, 0.0};
  f.count = 4;
  std::vector<std::uint8_t> out(quatd::client::encoded_size(f));
  quatd::client::encode_frame(f, out);
  return out;
}

void BM_RingWrite(benchmark::State& state) {
  quatd::client::ShmRingWriter w(56, 8192);
  const auto frame = quaternion_frame(1);
  for (auto _ : state)
    benchmark::DoNotOptimize(w.write(frame));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RingWrite);

void BM_RingWriteAndWake(benchmark::State& state) {
  quatd::client::ShmRingWriter w(56, 8192);
  const auto frame = quaternion_frame(1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(w.write(frame));
    w.wake();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RingWriteAndWake);

void BM_RingRead(benchmark::State& state) {
  quatd::client::ShmRingWriter w(56, 8192);
  quatd::client::ShmReader r(::dup(w.memfd()));
  const auto frame = quaternion_frame(1);
  for (auto _ : state) {
    w.write(frame);
    benchmark::DoNotOptimize(r.next_bytes());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RingRead);

}  // namespace

BENCHMARK_MAIN();
