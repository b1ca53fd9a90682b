#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# quatd's CPU per sample next to a bare relay's, both reading IMUF at RATE Hz from an emulated
# serial device on a pty and writing to CLIENTS Unix-socket clients (bench/serial_fanout_bench.cpp;
# figures, not verdicts; docs/event-loop.md). With SYSCALLS=1 also the system calls per sample
# by kind (perf trace -s, a second window). Extra arguments go to quatd's bench program, e.g.
# --only quatd.
#   bench/serial-fanout.sh [RATE=8000] [CLIENTS=1,100] [SECONDS=5] [bench options...]
# QUATD=PATH measures that quatd instead of the one built here (another version, or one started
# with options: a wrapper script); QUATD_BENCH_BUILD=0 builds nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
rate=${1:-8000}
clients=${2:-1,100}
seconds=${3:-5}
shift $(($# < 3 ? $# : 3))
build=${QUATD_BUILD_DIR:-build}
if [[ ${QUATD_BENCH_BUILD:-1} == 1 ]]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
  cmake --build "$build" -j"$(nproc)" --target quatd serial_fanout_bench >/dev/null
fi
args=(--rate "$rate" --clients "$clients" --seconds "$seconds")
[[ -n ${QUATD:-} ]] && args+=(--quatd "$QUATD")
if [[ ${SYSCALLS:-0} == 1 ]]; then
  command -v perf >/dev/null || { echo "SYSCALLS=1 needs perf (linux-perf)" >&2; exit 2; }
  args+=(--syscalls)
fi
"$build/bench/serial_fanout_bench" "${args[@]}" "$@"
