#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Soak figures (not a test): quatd on a `sim:` source with a few clients (one never reads)
# for SECONDS, sampling the daemon's VmRSS every INTERVAL seconds; prints the samples and
# whether the RSS stayed flat (last quarter's mean within 5 % / 1 MiB of the second quarter's).
#   scripts/bench-soak.sh [SECONDS=600] [INTERVAL=5] [INPUT_HZ=1000] [CLIENTS=20]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
interval=${2:-5}
input_hz=${3:-1000}
clients=${4:-20}
# shellcheck source=lib/bench-daemon.sh
source scripts/lib/bench-daemon.sh
pid="" work=""
load=""
trap 'kill "$pid" "$load" 2>/dev/null || true; [[ -n $work ]] && rm -rf "$work"' EXIT
start_quatd "$input_hz"
# Every 4th client at full rate, every 5th slow, every 10th never reads.
"$build/bench/quatd_load_client" "$work/q.sock" "$clients" "$seconds" 50 4 5 10 >"$work/load.txt" &
load=$!
: >"$work/rss.txt"
end=$((SECONDS + seconds))
while ((SECONDS < end)) && kill -0 "$pid" 2>/dev/null; do
  rss=$(awk '/VmRSS/ {print $2}' "/proc/$pid/status")
  echo "$((SECONDS)) $rss" >>"$work/rss.txt"
  sleep "$interval"
done
wait "$load" || true
echo "t_s VmRSS_KiB (every ${interval}s):"
awk '{printf "%s:%s ", $1, $2} END {print ""}' "$work/rss.txt"
cat "$work/load.txt"
grep VmHWM "/proc/$pid/status" | tr -s ' \t' ' '
awk '{ r[NR] = $2 } END {
  q = int(NR / 4); if (q < 1) { print "too few samples to judge"; exit }
  for (i = q + 1; i <= 2 * q; i++) a += r[i]; a /= q
  for (i = NR - q + 1; i <= NR; i++) b += r[i]; b /= q
  d = b - a; lim = (a * 0.05 > 1024) ? a * 0.05 : 1024
  printf "RSS second quarter %.0f KiB, last quarter %.0f KiB, change %+.0f KiB: %s\n",
         a, b, d, (d <= lim) ? "flat" : "GROWING" }' "$work/rss.txt"
kill -TERM "$pid"
wait "$pid" || true
