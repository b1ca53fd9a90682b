#!/bin/sh
# SPDX-License-Identifier: MIT
# bench-fuse.sh [LOG [QUATCTL...]]: samples per second of CPU time (user + system, of the whole
# process: start-up, reading, filter, writing) of `quatctl fuse LOG -o OUT`, the median of
# $REPS runs (default 9), for each QUATCTL given (default: the built one, $BUILD_DIR or build/),
# so that two builds can be compared in one run. LOG defaults to trial 21 of BROAD in
# ../shared/data/broad (or $BROAD_DIR); without it the script says so and exits 0. Not a test.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
broad=${BROAD_DIR:-$root/../shared/data/broad}
log=${1:-$broad/21_undisturbed_fast_combined.csv}
[ $# -ge 1 ] && shift
if [ ! -r "$log" ]; then
  echo "bench-fuse.sh: no $log (a BROAD trial; set BROAD_DIR or pass a log): skipped"
  exit 0
fi
[ $# -ge 1 ] || set -- "${BUILD_DIR:-$root/build}/quatctl/quatctl"
for q in "$@"; do
  [ -x "$q" ] || { echo "bench-fuse.sh: no $q (build target quatctl)" >&2; exit 2; }
done
python3 - "$log" "${REPS:-9}" "$@" <<'PY'
import os, re, resource, statistics, subprocess, sys, tempfile
log, reps, programs = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime
with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "out.csv")
    # One summary run each: the sample count, and the file in the page cache for every run.
    counts = {}
    for q in programs:
        err = subprocess.run([q, "fuse", log, "-o", out], check=True, capture_output=True,
                             text=True).stderr
        counts[q] = int(re.search(r"fused (\d+) samples", err).group(1))
    times = {q: [] for q in programs}
    for _ in range(reps):  # interleaved, so that a load that comes and goes hits all alike
        for q in programs:
            before = cpu()
            subprocess.run([q, "fuse", log, "-o", out, "-q"], check=True)
            times[q].append(cpu() - before)
print(f"log: {log}; median of {reps} runs, CPU time = user + system; "
      f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cpus")
for q in programs:
    t = statistics.median(times[q])
    print(f"{q}: {counts[q]} samples, {t * 1e3:7.1f} ms CPU, "
          f"{counts[q] / t / 1e6:5.2f} M samples/s (min {min(times[q]) * 1e3:.1f} ms)")
PY
