#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for $QUATD_FUZZ_SECONDS
# (default 20) from its seed corpus. A crash leaves its input in build-fuzz/crashes/ and fails.
# Every library is built with -fsanitize=fuzzer-no-link: without it only the fuzz target itself
# would report coverage and libFuzzer could not find its way into the parsers.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${QUATD_FUZZ_SECONDS:-20}
build=build-fuzz
CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DQUATD_BUILD_FUZZERS=ON -DQUATD_BUILD_TESTS=OFF -DQUATD_BUILD_BENCHMARKS=OFF \
  -DQUATD_SANITIZE=ON -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link" >/dev/null
targets=$(sed -n 's/^quatd_fuzzer(\([a-z0-9_]*\).*/\1/p' fuzz/CMakeLists.txt)
# shellcheck disable=SC2086
cmake --build "$build" -j"$(nproc)" --target $targets
mkdir -p "$build/crashes"
failed=0
for t in $targets; do
  corpus_seed="fuzz/corpus/${t%_fuzz}"
  work="$build/corpus/${t%_fuzz}"
  mkdir -p "$work"
  echo "== $t for ${seconds}s (seeds: $corpus_seed)"
  if ! "$build/fuzz/$t" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 \
      -artifact_prefix="$build/crashes/$t-" -print_final_stats=1 "$work" "$corpus_seed" \
      > "$build/$t.log" 2>&1; then
    echo "!! $t failed; see $build/$t.log and $build/crashes/"
    tail -30 "$build/$t.log"
    failed=1
  else
    grep -E 'stat::number_of_executed_units|cov:' "$build/$t.log" | tail -2
  fi
done
exit $failed
