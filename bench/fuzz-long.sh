#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The long fuzz run (docs/reliability.md "Fuzzing"): every libFuzzer target until it has used
# $QUATD_FUZZ_CPU_SECONDS (default 3600) of CPU time, not of wall-clock time, so that a run on
# a busy machine still does the work it claims. Each target runs in chunks of at most
# $QUATD_FUZZ_CHUNK_SECONDS (default 900) wall-clock seconds from its growing corpus; the CPU
# seconds each chunk used are added to build-fuzz/long/<target>.cpu, so an interrupted run
# resumes where it stopped (delete build-fuzz/long/ to start over). Runs at nice 19, and its
# scheduler autogroup too: with autogroups (the default on Debian) the nice value only ranks
# processes of one session against each other, and a fuzzer started from another terminal
# would take half the machine from a build. A crash leaves its input in build-fuzz/crashes/
# and fails.
#   QUATD_FUZZ_TARGETS="a b"  only these targets (default: all, fuzz/CMakeLists.txt)
#   QUATD_FUZZ_JOBS=N         targets fuzzed at a time (default 1)
#   QUATD_FUZZ_UNIT_TIMEOUT=S  one input may take this long (default 5 s; see starved())
set -euo pipefail
cd "$(dirname "$0")/.."
budget=${QUATD_FUZZ_CPU_SECONDS:-3600}
chunk=${QUATD_FUZZ_CHUNK_SECONDS:-900}
jobs=${QUATD_FUZZ_JOBS:-1}
unit_timeout=${QUATD_FUZZ_UNIT_TIMEOUT:-5}
build="build-fuzz"
targets=${QUATD_FUZZ_TARGETS:-$(sed -n 's/^quatd_fuzzer(\([a-z0-9_]*\).*/\1/p' fuzz/CMakeLists.txt)}
# scripts/fuzz.sh configures build-fuzz/ and builds the targets with the flags of its own runs.
QUATD_FUZZ_BUILD_ONLY=1 scripts/fuzz.sh >/dev/null
mkdir -p "$build/long" "$build/crashes"
echo 19 >/proc/self/autogroup 2>/dev/null || true

spent() { cat "$build/long/$1.cpu" 2>/dev/null || echo 0; }

fuzz_target() {
  local t=$1 used log
  log="$build/long/$t.log"
  mkdir -p "$build/corpus/${t%_fuzz}"
  while used=$(spent "$t") && ((used < budget)); do
    local left=$((budget - used))
    # A chunk's wall-clock limit is at least the CPU still owed: it cannot use more CPU than
    # wall-clock time, and on a busy machine it uses less.
    local wall=$((left < chunk ? left : chunk))
    local status=0
    /usr/bin/time -f '%U %S' -o "$build/long/$t.time" \
      nice -n 19 "$build/fuzz/$t" -max_total_time="$wall" -timeout="$unit_timeout" \
      -rss_limit_mb=2048 -artifact_prefix="$build/crashes/$t-" -print_final_stats=1 \
      "$build/corpus/${t%_fuzz}" "fuzz/corpus/${t%_fuzz}" >>"$log" 2>&1 || status=$?
    # GNU time writes the chunk's CPU time whatever the fuzzer's exit status.
    awk -v u="$used" 'NF == 2 { printf "%d\n", u + $1 + $2 }' "$build/long/$t.time" \
      >"$build/long/$t.cpu.new" && [ -s "$build/long/$t.cpu.new" ] &&
      mv "$build/long/$t.cpu.new" "$build/long/$t.cpu"
    ((status == 0)) && continue
    starved "$t" && continue
    echo "!! $t failed; see $log and $build/crashes/"
    return 1
  done
}

# libFuzzer's -timeout is wall-clock time: at nice 19 on a loaded machine a unit can wait for
# the CPU longer than that. A timeout whose input, run again at normal priority, finishes well
# within the limit was the machine's: its input is moved to long/starved/ and the run goes on.
# A real hang (or a slow input) still fails.
starved() {
  local t=$1 input
  tail -n 30 "$build/long/$t.log" | grep -q 'SUMMARY: libFuzzer: timeout' || return 1
  input=$(ls -t "$build/crashes/$t-timeout-"* 2>/dev/null | head -n 1)
  [ -n "$input" ] || return 1
  timeout "$unit_timeout" "$build/fuzz/$t" "$input" >/dev/null 2>&1 || return 1
  mkdir -p "$build/long/starved"
  mv "$input" "$build/long/starved/"
  echo "   $t: a timeout under load, not in the target ($(basename "$input") runs within ${unit_timeout} s alone)"
}

report() {
  local t=$1
  awk -v t="$t" -v cpu="$(spent "$t")" -v corpus="$(find "$build/corpus/${t%_fuzz}" -type f | wc -l)" '
    $2 == "INITED" && first == "" { for (i = 1; i <= NF; i++) if ($i == "cov:") first = $(i + 1) }
    $2 == "DONE" { for (i = 1; i <= NF; i++) if ($i == "cov:") end = $(i + 1) }
    /stat::number_of_executed_units/ { runs += $2 }
    END { printf "%-16s %7d %12d %9.0f %6s -> %-6s %7d\n", t, cpu, runs, runs / (cpu ? cpu : 1), first, end, corpus }
  ' "$build/long/$t.log"
}

echo "fuzzing each target for ${budget} CPU seconds, $jobs at a time (nice 19)"
failed=0
# shellcheck disable=SC2086
set -- $targets
while (($#)); do
  batch=("${@:1:jobs}")
  shift "${#batch[@]}"
  pids=()
  for t in "${batch[@]}"; do
    fuzz_target "$t" &
    pids+=($!)
  done
  for p in "${pids[@]}"; do wait "$p" || failed=1; done
done
printf '%-16s %7s %12s %9s %16s %7s\n' target cpu_s runs runs/cpu_s "coverage" corpus
# shellcheck disable=SC2086
for t in $targets; do report "$t"; done
exit $failed
