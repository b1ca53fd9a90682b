#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Quick start, part two (and what CI runs): install what is needed, build, and run the whole
# test suite (g++, build/), which also replays every fuzz corpus once.
# With QUATD_SANITIZERS=1 (before a merge; docs/contributing.md), it then builds the same
# suite and the libFuzzer targets once more with clang under AddressSanitizer +
# UndefinedBehaviorSanitizer (build-asan/), runs the suite there and every fuzz target briefly
# from that same tree (scripts/fuzz.sh). Any sanitizer report fails the run. A second full
# build more than doubles the run (two 2-core builds do not fit CI's time), hence opt-in. The
# daemon is single-threaded (one poll loop), so there is no ThreadSanitizer stage
# (docs/reliability.md).
#   QUATD_SANITIZERS=1: QUATD_SANITIZER_TESTS=0  skip the sanitizer tests
#                       QUATD_FUZZ=0             skip the fuzzers
#                       QUATD_FUZZ_SECONDS=N     seconds per fuzz target (default 10)
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
stage_start=$SECONDS
# Each banner says how long the stage before it took, in wall-clock and in CPU seconds of
# this script's children (user + system), so that a slow run on a busy machine can be told
# from a build that grew.
cpu_before=0
tick=$(getconf CLK_TCK)
# utime + stime of the finished children of this shell (fields 16 and 17 of /proc/PID/stat).
cpu_now() { awk -v tick="$tick" '{ print int(($16 + $17) / tick) }' "/proc/$$/stat"; }
stage() {
  local cpu
  cpu=$(cpu_now)
  if ((SECONDS > start)); then
    printf '   (%d s wall, %d s CPU)\n' "$((SECONDS - stage_start))" "$((cpu - cpu_before))"
  fi
  stage_start=$SECONDS
  cpu_before=$cpu
  printf '\n== %s (%s)\n' "$1" "$(date -u +%H:%M:%S)"
}
stage "install dependencies"
scripts/install-deps.sh

stage "build and test (${QUATD_BUILD_DIR:-build}, g++)"
# The libraries and programs at RelWithDebInfo's -O2 but without debug information, which
# costs a quarter of the compile time (CI only needs the test output; scripts/build.sh alone
# keeps RelWithDebInfo). The test executables' own code at -O0: it compiles in half the time,
# and what it checks is the optimized code it links.
scripts/build.sh -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" \
  -DQUATD_TEST_COMPILE_OPTIONS=-O0
(cd "${QUATD_BUILD_DIR:-build}" && ctest --output-on-failure -j"$(nproc)" --timeout 300)

sanitizers=${QUATD_SANITIZERS:-0}
sanitizer_tests=$((sanitizers && ${QUATD_SANITIZER_TESTS:-1}))
fuzz=$((sanitizers && ${QUATD_FUZZ:-1}))
if ((sanitizer_tests || fuzz)); then
  stage "build under ASan + UBSan with the fuzz targets (build-asan, clang)"
  # One clang tree serves both the suite and the fuzzers (QUATD_BUILD_FUZZERS puts libFuzzer's
  # coverage hooks in the libraries only). The code under test is built at -O1, which keeps
  # the instrumented run short; the test executables' own code at -O0, which compiles in a
  # third of the time and is as fully instrumented. Line tables are enough for the
  # sanitizers' stack traces. The sanitizers halt at the first report (UBSan through
  # -fno-sanitize-recover=all, set by QUATD_SANITIZE).
  # A tree left by an older g++ sanitizer stage cannot switch compilers in place.
  if [[ -f build-asan/CMakeCache.txt ]] &&
     ! grep -q '^CMAKE_CXX_COMPILER:[A-Z]*=.*clang++' build-asan/CMakeCache.txt; then
    rm -rf build-asan
  fi
  CC=clang CXX=clang++ QUATD_BUILD_DIR=build-asan scripts/build.sh -DCMAKE_BUILD_TYPE=Debug \
    -DCMAKE_CXX_FLAGS_DEBUG="-O1 -gline-tables-only" \
    -DQUATD_TEST_COMPILE_OPTIONS=-O0 -DQUATD_SANITIZE=ON -DQUATD_BUILD_FUZZERS=ON \
    -DQUATD_BUILD_BENCHMARKS=OFF
  export ASAN_OPTIONS=halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1
  export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
fi

if ((sanitizer_tests)); then
  stage "test under ASan + UBSan (build-asan)"
  # The install test builds an outside project against the installed package; that project
  # is not instrumented, so it is covered by the plain build only.
  (cd build-asan && ctest --output-on-failure -j"$(nproc)" --timeout 600 -E '^Install\.')
fi

if ((fuzz)); then
  stage "fuzz targets, ${QUATD_FUZZ_SECONDS:-10} s each (build-asan)"
  QUATD_FUZZ_BUILD_DIR=build-asan QUATD_FUZZ_SECONDS=${QUATD_FUZZ_SECONDS:-10} scripts/fuzz.sh
fi
stage "all checks passed in $((SECONDS - start)) s"
