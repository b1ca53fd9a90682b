#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Load figures (not a test): quatd on an 8 kHz `sim:` source with CLIENTS clients of mixed
# formats and encodings (bench/load_client.cpp: a quarter stream every record, the rest ask
# for RATE_HZ; every 10th reads once a second, every 25th never reads) for SECONDS. Prints
# records delivered, drops per kind of client, the daemon's CPU (from /proc/PID/stat) and
# peak RSS (VmHWM).
#   scripts/bench-load.sh [SECONDS=120] [CLIENTS=200] [INPUT_HZ=8000] [RATE_HZ=100]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-120}
clients=${2:-200}
input_hz=${3:-8000}
rate_hz=${4:-100}
# shellcheck source=lib/bench-daemon.sh
source scripts/lib/bench-daemon.sh
pid="" work=""
trap 'kill "$pid" 2>/dev/null || true; [[ -n $work ]] && rm -rf "$work"' EXIT
start_quatd "$input_hz" --max-clients $((clients + 8))
ticks() { awk '{print $14 + $15}' "/proc/$pid/stat"; }
hz=$(getconf CLK_TCK)
t0=$(date +%s.%N)
c0=$(ticks)
"$build/bench/quatd_load_client" "$work/q.sock" "$clients" "$seconds" "$rate_hz"
c1=$(ticks)
t1=$(date +%s.%N)
status=$(python3 - "$work/q.sock" <<'PY'
import json, socket, sys
s = socket.socket(socket.AF_UNIX); s.connect(sys.argv[1]); f = s.makefile('rb')
f.readline(); s.sendall(b'{"cmd":"status"}\n')
for line in f:
    j = json.loads(line)
    if j.get("class") == "STATUS":
        print(f'samples {j["samples"]}  input_rate_hz {j["rate_hz"]:.0f}  '
              f'dropped_all_clients {j["dropped_all_clients"]}  clients {j["clients"]}')
        break
PY
)
echo "daemon: $status"
awk -v c="$((c1 - c0))" -v hz="$hz" -v t0="$t0" -v t1="$t1" \
  'BEGIN { printf "daemon CPU %.1f %% of one core over %.1f s\n", 100 * c / hz / (t1 - t0), t1 - t0 }'
grep -E 'VmHWM|VmRSS' "/proc/$pid/status" | tr -s ' \t' ' '
kill -TERM "$pid"
wait "$pid" || true
