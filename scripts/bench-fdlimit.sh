#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Figures at the file-descriptor limit (not a test): quatd on a 1 kHz `sim:` source gets an
# RLIMIT_NOFILE of the descriptors it has open plus SPARE (prlimit on the running daemon),
# then CONNS connections are opened and held for SECONDS, so that accept() keeps failing with
# EMFILE while connections wait. Prints the daemon's CPU over that window (from
# /proc/PID/stat), the log lines and bytes it wrote meanwhile, and whether a new client is
# served once the held connections are closed.
#   scripts/bench-fdlimit.sh [SECONDS=10] [CONNS=200] [SPARE=8]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-10}
conns=${2:-200}
spare=${3:-8}
# shellcheck source=lib/bench-daemon.sh
source scripts/lib/bench-daemon.sh
pid="" work=""
trap 'kill "$pid" 2>/dev/null || true; [[ -n $work ]] && rm -rf "$work"' EXIT
start_quatd 1000 --max-clients $((conns + 8))
open=$(find "/proc/$pid/fd" -mindepth 1 | wc -l)
limit=$((open + spare))
prlimit --pid "$pid" --nofile="$limit:$limit"
echo "daemon has $open descriptors open; RLIMIT_NOFILE set to $limit"
ticks() { awk '{print $14 + $15}' "/proc/$pid/stat"; }
hz=$(getconf CLK_TCK)
python3 - "$work/q.sock" "$conns" "$seconds" "$pid" "$hz" "$work/quatd.log" <<'PY'
import os, socket, sys, time
path, conns, seconds, pid, hz, log = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), \
    sys.argv[4], int(sys.argv[5]), sys.argv[6]
def ticks():
    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return int(f[11]) + int(f[12])
held = []
for _ in range(conns):
    s = socket.socket(socket.AF_UNIX)
    s.setblocking(False)
    try:
        s.connect(path)
    except BlockingIOError:
        pass  # the listen backlog is full: this one waits in connect
    held.append(s)
time.sleep(0.5)  # let the daemon reach its limit
size0, lines0 = os.path.getsize(log), open(log, "rb").read().count(b"\n")
c0, t0 = ticks(), time.monotonic()
time.sleep(seconds)
c1, t1 = ticks(), time.monotonic()
size1, lines1 = os.path.getsize(log), open(log, "rb").read().count(b"\n")
dt = t1 - t0
print(f"at the limit for {dt:.1f} s with {conns} connections: daemon CPU "
      f"{100.0 * (c1 - c0) / hz / dt:.1f} % of one core, {lines1 - lines0} log lines "
      f"({(lines1 - lines0) / dt:.1f}/s, {size1 - size0} bytes)")
for s in held:
    s.close()
time.sleep(0.5)
t = time.monotonic()
s = socket.socket(socket.AF_UNIX)
s.settimeout(10)
s.connect(path)
f = s.makefile("rb")
greeting = f.readline()
s.sendall(b'{"cmd":"status"}\n')
status = f.readline()
ok = greeting.startswith(b'{"class":"VERSION"') and b'"STATUS"' in status
print(f"after closing them: a new client is {'served' if ok else 'NOT served'} "
      f"({time.monotonic() - t:.2f} s to greeting and status)")
PY
echo "log lines about accept: $(grep -c 'accept' "$work/quatd.log" || true)"
kill -TERM "$pid"
wait "$pid" || true
