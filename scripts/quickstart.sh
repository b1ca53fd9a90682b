#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Quick start, part one: install what is needed, build, fuse the bundled BROAD recording, then
# run the daemon on a replay of it (four times faster than recorded, so it ends in about 8 s)
# with a live `quatctl watch`. Works as root and as a normal user; leaves nothing running.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
# Only the two programs it runs (the test suite is scripts/test.sh's business), with the flags
# of test.sh's plain build, so that the second quick-start command reuses these objects.
QUATD_TARGETS="quatd quatctl" scripts/build.sh -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG"
build=${QUATD_BUILD_DIR:-build}
log=data/broad_21_fast_combined_30-60s.csv
quatctl=$build/quatctl/quatctl
quatd=$build/daemon/quatd

echo
echo "== quatctl fuse $log -o $build/quickstart-orientation.csv"
"$quatctl" fuse "$log" -o "$build/quickstart-orientation.csv"
echo
echo "first rows of the output (t,qw,qx,qy,qz):"
grep -v '^#' "$build/quickstart-orientation.csv" | sed -n '2,4p'

sock=$PWD/$build/quickstart.sock
root=()
[ "$(id -u)" -eq 0 ] && root=(--allow-root)  # quatd refuses root unless told
daemon_pid=
stop() {
  if [ -n "$daemon_pid" ]; then
    kill "$daemon_pid" 2>/dev/null || true
    wait "$daemon_pid" 2>/dev/null || true
  fi
}
trap stop EXIT INT TERM

echo
echo "== quatd --source 'replay:$log?speed=4' --socket $sock"
"$quatd" --source "replay:$log?speed=4" --socket "$sock" --log-target stderr --log-level warn \
  "${root[@]}" &
daemon_pid=$!
for _ in $(seq 1 250); do
  [ -S "$sock" ] && break
  kill -0 "$daemon_pid" 2>/dev/null || { echo "quickstart: quatd exited" >&2; exit 1; }
  sleep 0.02
done
echo "== quatctl watch --socket $sock --format euler --deg --rate 2"
echo "   (yaw, pitch, roll in degrees, two records per second of recording, until the replay ends)"
# The watch ends by itself when the replay does; the daemon then exits 0.
"$quatctl" watch --socket "$sock" --format euler --deg --rate 2 --timeout 10
wait "$daemon_pid"
daemon_pid=
echo
"$quatctl" --version >/dev/null && echo "quickstart: done (quatd has exited)."
