# SPDX-License-Identifier: MIT
# Sourced by the bench scripts: builds quatd and the load client, then starts quatd on an
# `sim:` vehicle source in a fresh work directory and waits for its socket.
#   start_quatd INPUT_HZ [quatd options...]   sets build, work, pid (the daemon)
# QUATD=PATH runs that executable instead of the one built here (to compare with another
# version); QUATD_BENCH_BUILD=0 builds nothing (what is there is used).
# The caller's EXIT trap should kill "$pid" and remove "$work".
start_quatd() {
  local input_hz=$1
  shift
  build=${QUATD_BUILD_DIR:-build}
  if [[ ${QUATD_BENCH_BUILD:-1} == 1 ]]; then
    cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
    local targets=(quatd_load_client)
    [[ -z ${QUATD:-} ]] && targets+=(quatd)
    cmake --build "$build" -j"$(nproc)" --target "${targets[@]}" >/dev/null
  fi
  work=$(mktemp -d)
  local root=()
  [[ $(id -u) == 0 ]] && root=(--allow-root)
  "${QUATD:-$build/daemon/quatd}" --source "sim:?motion=vehicle&rate=$input_hz" --socket "$work/q.sock" \
    --log-target stderr "${root[@]}" "$@" 2>"$work/quatd.log" &
  pid=$!
  for _ in $(seq 200); do [[ -S $work/q.sock ]] && return 0; sleep 0.05; done
  echo "quatd did not open its socket; its log:" >&2
  cat "$work/quatd.log" >&2
  return 1
}
