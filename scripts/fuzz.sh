#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for $QUATD_FUZZ_SECONDS
# (default 20) from its seed corpus, $QUATD_FUZZ_JOBS targets at a time (default: one per
# core; each target is one single-threaded process). A crash leaves its input in
# <build>/crashes/ and fails.
# With QUATD_BUILD_FUZZERS every library is built with -fsanitize=fuzzer-no-link: without it
# only the fuzz target itself would report coverage and libFuzzer could not find its way into
# the parsers.
#   QUATD_FUZZ_BUILD_DIR=dir  use that tree, already configured with clang and
#                             -DQUATD_BUILD_FUZZERS=ON -DQUATD_SANITIZE=ON (scripts/test.sh
#                             passes its sanitizer tree), instead of configuring build-fuzz/
#   QUATD_FUZZ_BUILD_ONLY=1   build the targets, run none
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${QUATD_FUZZ_SECONDS:-20}
jobs=${QUATD_FUZZ_JOBS:-$(nproc)}
build=${QUATD_FUZZ_BUILD_DIR:-build-fuzz}
if [[ -z ${QUATD_FUZZ_BUILD_DIR:-} ]]; then
  CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DQUATD_BUILD_FUZZERS=ON -DQUATD_BUILD_TESTS=OFF -DQUATD_BUILD_BENCHMARKS=OFF \
    -DQUATD_SANITIZE=ON >/dev/null
elif ! grep -q '^QUATD_BUILD_FUZZERS:BOOL=ON$' "$build/CMakeCache.txt" 2>/dev/null ||
     ! grep -q '^QUATD_SANITIZE:BOOL=ON$' "$build/CMakeCache.txt"; then
  echo "fuzz.sh: $build is not configured with -DQUATD_BUILD_FUZZERS=ON -DQUATD_SANITIZE=ON" >&2
  exit 2
fi
targets=$(sed -n 's/^quatd_fuzzer(\([a-z0-9_]*\).*/\1/p' fuzz/CMakeLists.txt)
# shellcheck disable=SC2086
cmake --build "$build" -j"$(nproc)" --target $targets
mkdir -p "$build/crashes"
# bench/fuzz-long.sh builds here and runs the targets its own way.
[[ ${QUATD_FUZZ_BUILD_ONLY:-0} == 1 ]] && exit 0

# One line per target from its log: seed files, coverage (libFuzzer's "cov", edges) once the
# seeds are in and at the end, and the number of inputs run.
summary() {
  awk -v t="$1" '
    $2 == "INITED" { for (i = 1; i <= NF; i++) if ($i == "cov:") start = $(i + 1) }
    $2 == "DONE"   { for (i = 1; i <= NF; i++) if ($i == "cov:") end = $(i + 1) }
    /^INFO: seed corpus: files:/ { seeds = $5 }
    /stat::number_of_executed_units/ { runs = $2 }
    END { printf "   %-16s %4s seed files, coverage %s at the seeds -> %s, %s runs\n", t, seeds, start, end, runs }
  ' "$build/$1.log"
}

echo "fuzzing $(wc -w <<<"$targets") targets for ${seconds}s each, $jobs at a time"
failed=0
# shellcheck disable=SC2086
set -- $targets
while (($#)); do
  batch=("${@:1:jobs}")
  shift "${#batch[@]}"
  pids=()
  for t in "${batch[@]}"; do
    mkdir -p "$build/corpus/${t%_fuzz}"
    "$build/fuzz/$t" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 \
      -artifact_prefix="$build/crashes/$t-" -print_final_stats=1 \
      "$build/corpus/${t%_fuzz}" "fuzz/corpus/${t%_fuzz}" >"$build/$t.log" 2>&1 &
    pids+=($!)
  done
  for i in "${!batch[@]}"; do
    t=${batch[$i]}
    if wait "${pids[$i]}"; then
      summary "$t"
    else
      echo "!! $t failed; see $build/$t.log and $build/crashes/"
      tail -30 "$build/$t.log"
      failed=1
    fi
  done
done
exit $failed
