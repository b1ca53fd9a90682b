#!/bin/sh
# SPDX-License-Identifier: MIT
# bench-fusion.sh [LOG]: ns/sample of the bare gyro step and of Filter::update (6D, 9D, with and
# without the uncertainty) over LOG held in memory (default: the excerpt in data/;
# $QUATD_BENCH_LOG works too), and the
# filter/integration cost ratios. Needs a built bench ($BUILD_DIR, else build/).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
bench=${BUILD_DIR:-$root/build}/bench/fusion_bench
[ -x "$bench" ] || { echo "bench-fusion.sh: no $bench (build target fusion_bench)" >&2; exit 2; }
[ $# -ge 1 ] && export QUATD_BENCH_LOG="$1"
out=$(mktemp)
trap 'rm -f "$out"' EXIT INT TERM
"$bench" --benchmark_repetitions="${REPS:-5}" --benchmark_report_aggregates_only=true \
  --benchmark_format=json >"$out"
python3 - "$out" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
ns = {}
for b in d["benchmarks"]:
    if b.get("aggregate_name") == "median":
        ns[b["run_name"]] = b["ns_per_sample"] * 1e9
ctx = d["context"]
print(f"machine: {ctx.get('host_name')}, {ctx.get('num_cpus')} cpus @ {ctx.get('mhz_per_cpu')} MHz;"
      f" median of {d['benchmarks'][0].get('repetitions', '?')} runs")
g = ns["BM_GyroIntegration"]
for k, label in [("BM_GyroIntegration", "integrate (bare gyro step)"),
                 ("BM_Filter6D", "Filter::update 6D"), ("BM_Filter9D", "Filter::update 9D")]:
    print(f"{label:<28} {ns[k]:7.1f} ns/sample   x{ns[k] / g:5.2f}")
for k, label in [("BM_Filter6DReadingOrientation", "6D, orientation() read each"),
                 ("BM_Filter9DReadingOrientation", "9D, orientation() read each")]:
    print(f"{label:<28} {ns[k]:7.1f} ns/sample   x{ns[k] / g:5.2f}")
online = ns["BM_Filter9DOnlineCalibration"]
print(f"9D with the online calibration {online:7.1f} ns/sample, x{online / ns['BM_Filter9D']:5.3f}"
      " of 9D (docs/calibration.md)")
# The uncertainty (docs/uncertainty.md): the filter with it against the filter without.
for k, label in [("BM_Filter6D", "6D"), ("BM_Filter9D", "9D")]:
    off = ns[k + "NoUncertainty"]
    print(f"uncertainty, {label}: {ns[k] - off:+6.1f} ns/sample, with/without x{ns[k] / off:5.3f}")
r = ns["BM_Filter9DReadingUncertainty"]
print(f"9D reading uncertainty() every sample: {r:7.1f} ns/sample,"
      f" x{r / ns['BM_Filter9DNoUncertainty']:5.3f} of 9D without")
PY
