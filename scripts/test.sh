#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Quick start, part two (and what CI runs): install what is needed, build, and run the whole
# test suite; then the same suite under AddressSanitizer + UndefinedBehaviorSanitizer
# (build-asan/), and every libFuzzer target briefly (scripts/fuzz.sh). Any sanitizer report
# fails the run. The daemon is single-threaded (one poll loop), so there is no ThreadSanitizer
# stage (docs/reliability.md).
#   QUATD_SANITIZER_TESTS=0  skip the sanitizer build      QUATD_FUZZ_SECONDS=N  (default 15)
#   QUATD_FUZZ=0             skip the fuzzers
set -euo pipefail
cd "$(dirname "$0")/.."
stage() { printf '\n== %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"; }
start=$SECONDS
scripts/install-deps.sh
stage "build and test (${QUATD_BUILD_DIR:-build})"
scripts/build.sh
(cd "${QUATD_BUILD_DIR:-build}" && ctest --output-on-failure -j"$(nproc)" --timeout 300)

if [[ ${QUATD_SANITIZER_TESTS:-1} != 0 ]]; then
  stage "build and test under ASan + UBSan (build-asan)"
  # -O1 keeps the instrumented build and run short; the sanitizers halt at the first report
  # (UBSan through -fno-sanitize-recover=all, set by QUATD_SANITIZE).
  QUATD_BUILD_DIR=build-asan scripts/build.sh -DCMAKE_BUILD_TYPE=Debug \
    -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" -DQUATD_SANITIZE=ON -DQUATD_BUILD_BENCHMARKS=OFF
  export ASAN_OPTIONS=halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1
  export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
  # The install test builds an outside project against the installed package; that project
  # is not instrumented, so it is covered by the plain build only.
  (cd build-asan && ctest --output-on-failure -j"$(nproc)" --timeout 600 -E '^Install\.')
fi

if [[ ${QUATD_FUZZ:-1} != 0 ]]; then
  stage "fuzz targets, ${QUATD_FUZZ_SECONDS:-15} s each"
  QUATD_FUZZ_SECONDS=${QUATD_FUZZ_SECONDS:-15} scripts/fuzz.sh
fi
stage "all checks passed in $((SECONDS - start)) s"
