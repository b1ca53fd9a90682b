#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# quatd under a booted systemd, as a user gets it: a minimal Debian 12 root filesystem
# (mmdebstrap, cached between runs), quatd installed into a copy of it with DESTDIR and the
# prefix /usr, booted with systemd-nspawn (systemd 252 as PID 1, private network, unified
# cgroup hierarchy with BPF allowed so that DeviceAllow= and IPAddressDeny= are enforced),
# then checked from inside: sysusers and tmpfiles at boot, socket activation, Type=notify
# readiness and status text, the watchdog restarting a daemon whose source goes quiet, reload
# keeping clients, stop/start keeping the gyro bias, the journal identifier, the device sandbox
# enforced, the exposure score; quatd-web, quatd-ros2 and quatd-mqtt as their own units; then
# the Debian package: installed with apt-get (its
# dependencies resolved from the cached archive, offline), started, removed, purged.
#
#   booted_test.sh BUILD_DIR PACKAGE_DIR   (PACKAGE_DIR: where tests/install/package_test.sh put
#                                           quatd_*.deb)
# Exit 77 (ctest: skipped) with a loud message when this machine cannot boot a container; with
# CI=true that is a failure instead. QUATD_TEST_ROOTFS_CACHE (default /var/cache/quatd-test)
# holds the root filesystem; only its package list decides when it is built again.
set -euo pipefail
build_dir=$(cd "$1" && pwd)
deb=$(find "$(cd "$2" 2>/dev/null && pwd)" -maxdepth 1 -name 'quatd_*.deb' 2>/dev/null | head -1 || true)
cache=${QUATD_TEST_ROOTFS_CACHE:-/var/cache/quatd-test}
t0=$SECONDS
phase() { printf '[%3d s] %s\n' "$((SECONDS - t0))" "$*"; }
fail() { echo "booted test: FAILED: $*" >&2; exit 1; }
cannot_boot() {
  local banner='!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!!'
  if [ "${CI:-}" = true ]; then fail "this CI machine cannot boot the test container: $*"; fi
  printf '%s\n!!! SKIPPED: quatd was NOT tested under a booted systemd:\n!!! %s\n%s\n' \
    "$banner" "$*" "$banner" >&2
  exit 77
}

# -- can this machine boot a container? --------------------------------------------------
[ "$(id -u)" = 0 ] || cannot_boot "systemd-nspawn needs root (running as uid $(id -u))"
for tool in systemd-nspawn mmdebstrap nsenter dpkg-deb; do
  command -v "$tool" >/dev/null ||
    cannot_boot "$tool is not installed (scripts/install-deps.sh installs it)"
done
grep -q ' cgroup2 ' /proc/mounts ||
  cannot_boot "the kernel offers no cgroup2 hierarchy (needed for the container's unified hierarchy)"
[ -f "$deb" ] || fail "no quatd_*.deb in $2 (tests/install/package_test.sh builds it)"

# -- the root filesystem, built once per package list ------------------------------------
# Installed: what boots. Downloaded only (apt lists and .debs kept): the package's
# dependencies, so that apt-get resolves them inside the container as on a user's machine.
installed=systemd,systemd-sysv,dbus
depends=$(dpkg-deb -f "$deb" Depends | sed -e 's/([^)]*)//g' -e 's/|[^,]*//g' -e 's/,/ /g' |
  tr -s ' ' '\n' | sed '/^$/d' | sort -u | tr '\n' ' ')
key=$(printf 'v1 bookworm minbase %s | %s' "$installed" "$depends" | sha256sum | cut -c1-16)
rootfs=$cache/rootfs-$key
if [ ! -d "$rootfs" ]; then
  phase "building the root filesystem (mmdebstrap; cached in $rootfs)"
  mkdir -p "$cache"
  rm -rf "$cache"/rootfs-* "$cache"/building-*
  # shellcheck disable=SC2016 # $1 and $MMDEBSTRAP_APT_CONFIG are mmdebstrap's, in the hook
  mmdebstrap --quiet --variant=minbase --include="$installed" --skip=cleanup/apt \
    --customize-hook='rm -f "$1"/var/cache/apt/archives/*.deb' \
    --customize-hook='APT_CONFIG="$MMDEBSTRAP_APT_CONFIG" apt-get --yes --download-only install '"$depends" \
    bookworm "$cache/building-$key" >"$cache/mmdebstrap.log" 2>&1 ||
    cannot_boot "mmdebstrap could not build the root filesystem (network?): $(tail -3 "$cache/mmdebstrap.log")"
  mv "$cache/building-$key" "$rootfs"
  phase "root filesystem built"
else
  phase "root filesystem from the cache ($rootfs)"
fi

# -- a writable copy: an overlay on the cached tree ---------------------------------------
work=$(mktemp -d /tmp/quatd-booted.XXXXXX)
root=$work/root
nspawn_pid=
leader=
cleanup() {
  set +e
  [ -n "${deadline_pid:-}" ] && kill "$deadline_pid" 2>/dev/null
  if [ -n "$nspawn_pid" ] && kill -0 "$nspawn_pid" 2>/dev/null; then
    [ -n "$leader" ] && nsenter -t "$leader" -a systemctl poweroff >/dev/null 2>&1
    for _ in $(seq 1 150); do kill -0 "$nspawn_pid" 2>/dev/null || break; sleep 0.2; done
    kill -KILL "$nspawn_pid" 2>/dev/null
    wait "$nspawn_pid" 2>/dev/null
  fi
  mountpoint -q "$root" && umount "$root"
  rm -rf "$work"
}
trap cleanup EXIT
# A signal (ctest's timeout, ^C) still powers the container off and removes the copy; so does
# this script's own deadline, which comes before ctest's (TIMEOUT 600).
trap 'echo "booted test: stopped by a signal or its 540 s deadline" >&2; exit 1' TERM INT HUP
# Detached from this script's output, which ctest reads until every writer has closed it.
(
  trap 'kill "$sleeper" 2>/dev/null' TERM
  sleep 540 &
  sleeper=$!
  wait "$sleeper" && kill -TERM $$
) </dev/null >/dev/null 2>&1 &
deadline_pid=$!
mkdir -p "$root" "$work/upper" "$work/overlay-work"
if ! mount -t overlay overlay -o "lowerdir=$rootfs,upperdir=$work/upper,workdir=$work/overlay-work" \
  "$root" 2>/dev/null; then
  phase "no overlay file system here: copying the root filesystem"
  cp -a "$rootfs/." "$root/"
fi

# -- quatd installed as the package installs it (DESTDIR, prefix /usr) --------------------
# Into a staging tree first: its file list is what the package phase removes again.
DESTDIR=$work/stage cmake --install "$build_dir" --prefix /usr >/dev/null
(cd "$work/stage" && find . \( -type f -o -type l \) | sed 's|^\.||') >"$work/staged-files"
cp -a "$work/stage/." "$root/"
grep -qx 'ExecStart=/usr/sbin/quatd --config /etc/quatd/quatd.toml' \
  "$root/usr/lib/systemd/system/quatd.service" ||
  fail "the unit installed with --prefix /usr does not start /usr/sbin/quatd with /etc/quatd: $(grep ExecStart "$root/usr/lib/systemd/system/quatd.service")"
! grep -q '^quatd:' "$root/etc/passwd" || fail "the image has a quatd user before boot"
# The run-time libraries, by the names the package declares (apt resolves them and what they
# need from the cached archive, offline; Depends only: the archive holds no Recommends, such as
# libjs-three's javascript-common).
run_in_root() { systemd-nspawn --quiet -D "$root" --private-network --register=no --keep-unit "$@"; }
# shellcheck disable=SC2086 # one word per package
run_in_root env DEBIAN_FRONTEND=noninteractive apt-get install --yes --no-install-recommends \
  --no-download --quiet=2 $depends >"$work/apt-deps.log" 2>&1 ||
  fail "the package's Depends do not install from Debian 12: $(tail -5 "$work/apt-deps.log")"
missing=$(run_in_root ldd /usr/sbin/quatd /usr/bin/quatctl 2>/dev/null | grep 'not found' || true)
[ -z "$missing" ] || fail "with only the declared dependencies installed: $missing"
# The configuration a user writes: an emulated chip, so that the service streams.
sed -i 's|^uri = .*|uri = "sim:?chip=mpu6500\&rate=200"|' "$root/etc/quatd/quatd.toml"
systemctl --root="$root" enable quatd.socket >/dev/null 2>&1
cp "$deb" "$root/root/"

# -- boot --------------------------------------------------------------------------------
phase "booting (systemd-nspawn -b)"
boot_start=$SECONDS
# The unified hierarchy gives systemd cgroup2 inside the container; the bpf() system call
# (withheld by nspawn's default system call filter) lets it attach the device and IP filters.
# Without either, systemd 252 silently runs DeviceAllow= and IPAddressDeny= units unrestricted.
SYSTEMD_NSPAWN_UNIFIED_HIERARCHY=1 systemd-nspawn --quiet -D "$root" -b \
  --private-network --register=no --keep-unit --machine="quatd-test-$$" \
  --system-call-filter=bpf \
  </dev/null >"$work/console.log" 2>&1 &
nspawn_pid=$!
# The container's PID 1, a child or grandchild of systemd-nspawn: the process whose innermost
# PID (the last NSpid) is 1, once it runs systemd (before that exec it is nspawn's own child,
# still setting up the container's mounts).
find_leader() {
  local p
  for p in $(pgrep -P "$nspawn_pid") $(pgrep -P "$(pgrep -d, -P "$nspawn_pid")" 2>/dev/null); do
    [ "$(cat "/proc/$p/comm" 2>/dev/null)" = systemd ] &&
      awk '/^NSpid:/ { exit !(NF > 2 && $NF == 1) }' "/proc/$p/status" 2>/dev/null &&
      echo "$p" && return 0
  done
  return 1
}
for _ in $(seq 1 300); do
  kill -0 "$nspawn_pid" 2>/dev/null ||
    cannot_boot "systemd-nspawn exited at once: $(tail -5 "$work/console.log")"
  leader=$(find_leader) && break
  sleep 0.1
done
[ -n "$leader" ] || cannot_boot "no systemd came up in the container: $(tail -5 "$work/console.log")"
# Every command below runs inside the container's namespaces.
in_ct() { nsenter -t "$leader" -a "$@"; }
# Polled: `is-system-running --wait` gives up at once while systemd's bus is not up yet.
state=
for _ in $(seq 1 600); do
  state=$(in_ct systemctl is-system-running 2>&1 || true)
  case $state in
    running | degraded | maintenance | stopping) break ;;
  esac
  sleep 0.2
done
[ "$state" = running ] ||
  cannot_boot "the container's systemd did not reach 'running' ($state): $(in_ct systemctl --failed --no-legend 2>&1 | head -5)"
boot_s=$((SECONDS - boot_start))
phase "booted in $boot_s s"
[ "$(in_ct stat -fc %T /sys/fs/cgroup)" = cgroup2fs ] || cannot_boot "no unified cgroup hierarchy in the container"

# -- the sandbox mechanisms are enforced at all -------------------------------------------
# (otherwise every sandbox check below would pass for nothing)
in_ct mknod -m 0666 /dev/quatd-unlisted c 10 200 # the numbers of /dev/net/tun
out=$(in_ct systemd-run --quiet --pipe --wait -p DevicePolicy=closed \
  sh -c 'exec 3<>/dev/quatd-unlisted && echo opened' 2>&1 || true)
[ "$out" != opened ] || cannot_boot "DevicePolicy= is not enforced in the container (no BPF device filter)"
out=$(in_ct systemd-run --quiet --pipe --wait -p IPAddressDeny=any \
  timeout 3 bash -c 'exec 3<>/dev/tcp/127.0.0.1/9' 2>&1 || true)
case $out in
  *refused*) cannot_boot "IPAddressDeny= is not enforced in the container (no BPF firewall)" ;;
esac

# -- sysusers and tmpfiles ran at boot ---------------------------------------------------
phase "sysusers, tmpfiles, socket activation"
in_ct getent passwd quatd | grep -q ':/var/lib/quatd:' || fail "systemd-sysusers did not create the quatd user"
in_ct id -nG quatd | grep -qw dialout || fail "quatd is not in dialout"
# The socket unit would create /run/quatd owned by root; tmpfiles.d makes it quatd's.
[ "$(in_ct stat -c %U:%G /run/quatd)" = quatd:quatd ] ||
  fail "systemd-tmpfiles did not create /run/quatd for quatd: $(in_ct stat -c %U:%G /run/quatd)"

# -- socket activation -------------------------------------------------------------------
in_ct test -S /run/quatd/quatd.sock || fail "quatd.socket did not create /run/quatd/quatd.sock"
[ "$(in_ct systemctl is-active quatd.service)" = inactive ] || fail "quatd.service runs before any client"
in_ct timeout 60 quatctl status >"$work/status.txt" 2>&1 || fail "the first quatctl status failed: $(cat "$work/status.txt")"
# Active (not "activating") only once quatd has sent READY=1 with its first sample.
active_state() { in_ct systemctl show -P ActiveState quatd.service; }
wait_for_state() {
  for _ in $(seq 1 300); do [ "$(active_state)" = "$1" ] && return 0; sleep 0.1; done
  return 1
}
wait_for_state active || fail "quatctl status did not start quatd.service: $(active_state)"

# -- readiness and status text -------------------------------------------------------------
status_ok=
for _ in $(seq 1 100); do
  status_text=$(in_ct systemctl show -P StatusText quatd.service)
  [[ $status_text =~ ^streaming\ [0-9.]+\ Hz,\ [0-9]+\ clients$ ]] && status_ok=yes && break
  sleep 0.1
done
[ -n "$status_ok" ] || fail "status text '$status_text' is not 'streaming RATE Hz, N clients'"
[ "$(in_ct systemctl show -P Type quatd.service)" = notify ] || fail "quatd.service is not Type=notify"

# -- journal identifier ------------------------------------------------------------------
in_ct journalctl -t quatd -b --no-pager -q | grep -q 'source ' ||
  fail "journalctl -t quatd finds no line of the daemon: $(in_ct journalctl -u quatd -b --no-pager | tail -3)"

# -- reload keeps clients ----------------------------------------------------------------
phase "reload, watch exit status, stop/start with the gyro bias"
pid_before=$(in_ct systemctl show -P MainPID quatd.service)
in_ct quatctl watch --json --rate 20 --count 60 >"$work/watch.jsonl" 2>"$work/watch.err" &
watch_pid=$!
for _ in $(seq 1 100); do [ -s "$work/watch.jsonl" ] && break; sleep 0.1; done
[ -s "$work/watch.jsonl" ] || fail "quatctl watch got no record: $(cat "$work/watch.err")"
in_ct systemctl reload quatd.service
wait "$watch_pid" || fail "quatctl watch failed across a reload (status $?): $(cat "$work/watch.err")"
[ "$(wc -l <"$work/watch.jsonl")" = 60 ] || fail "the watch across a reload got $(wc -l <"$work/watch.jsonl") of 60 records"
[ "$(in_ct systemctl show -P MainPID quatd.service)" = "$pid_before" ] || fail "the reload restarted quatd"
in_ct journalctl -t quatd -b --no-pager -q | grep -q 'SIGHUP: filter, calibration and output settings reloaded' ||
  fail "quatd did not log the reload"

# -- quatctl watch's exit status: the daemon stopping vs the daemon killed -----------------
start_watch() {
  rm -f "$work/watch.jsonl"
  in_ct quatctl watch --json --rate 10 >"$work/watch.jsonl" 2>"$work/watch.err" &
  watch_pid=$!
  for _ in $(seq 1 100); do [ -s "$work/watch.jsonl" ] && return 0; sleep 0.1; done
  fail "quatctl watch got no record: $(cat "$work/watch.err")"
}
start_watch
in_ct systemctl stop quatd.service 2>/dev/null
rc=0
wait "$watch_pid" || rc=$?
[ "$rc" = 0 ] || fail "quatctl watch exited $rc when quatd stopped in order: $(cat "$work/watch.err")"

# -- stop/start keeps the gyro bias ------------------------------------------------------
in_ct test -s /var/lib/quatd/gyro_bias.json || fail "no gyro bias saved at stop in /var/lib/quatd"
saved=$(in_ct cat /var/lib/quatd/gyro_bias.json)
in_ct systemctl start quatd.service
wait_for_state active || fail "quatd did not start again: $(active_state)"
in_ct journalctl -t quatd -b --no-pager -q | grep -q 'gyro bias from /var/lib/quatd/gyro_bias.json' ||
  fail "the restarted quatd did not load the saved gyro bias ($saved)"

start_watch
in_ct systemctl kill --signal=KILL quatd.service
rc=0
wait "$watch_pid" || rc=$?
[ "$rc" = 3 ] || fail "quatctl watch exited $rc, not 3, when quatd was killed: $(cat "$work/watch.err")"

# -- the watchdog restarts a daemon whose source goes quiet --------------------------------
phase "watchdog"
in_ct systemctl stop quatd.service 2>/dev/null
in_ct systemctl reset-failed quatd.service 2>/dev/null || true
in_ct sed -i 's|^uri = .*|uri = "sim:?chip=mpu6500\&rate=200\&faults=nak@2+600"|' /etc/quatd/quatd.toml
in_ct systemctl start quatd.service
restarted=
for _ in $(seq 1 300); do
  if in_ct journalctl -u quatd.service -b --no-pager -q | grep -q 'Watchdog timeout'; then
    [ "$(in_ct systemctl show -P NRestarts quatd.service)" -ge 1 ] && restarted=yes && break
  fi
  sleep 0.1
done
[ -n "$restarted" ] || fail "the watchdog did not restart quatd whose source went quiet: $(in_ct systemctl status quatd.service --no-pager | tail -5)"
in_ct systemctl stop quatd.service 2>/dev/null
in_ct systemctl reset-failed quatd.service 2>/dev/null || true
in_ct sed -i 's|^uri = .*|uri = "sim:?chip=mpu6500\&rate=200"|' /etc/quatd/quatd.toml

# -- the device sandbox of quatd.service -------------------------------------------------
phase "sandbox, exposure"
# A listed device (/dev/ttyUSB0, here with the numbers of /dev/fuse so that it opens) is
# usable from the service; an unlisted one is refused. The probe runs as ExecStartPre= of
# the real unit: same user, cgroup and filters as quatd.
in_ct mknod -m 0666 /dev/ttyUSB0 c 10 229
probe() {
  in_ct mkdir -p /run/systemd/system/quatd.service.d
  printf '[Service]\nExecStartPre=/bin/sh -c "exec 3<>%s"\n' "$1" |
    in_ct tee /run/systemd/system/quatd.service.d/probe.conf >/dev/null
  in_ct systemctl daemon-reload
  in_ct systemctl start quatd.service 2>/dev/null
}
probe /dev/ttyUSB0 || fail "the service cannot open a device its DeviceAllow= lists"
in_ct systemctl stop quatd.service 2>/dev/null
if probe /dev/quatd-unlisted; then fail "the service opened a device DeviceAllow= does not list"; fi
in_ct journalctl -u quatd.service -b --no-pager -q | grep -q 'quatd-unlisted: Operation not permitted' ||
  fail "the unlisted device was not refused by the device filter: $(in_ct journalctl -u quatd.service -b --no-pager | tail -3)"
in_ct systemctl stop quatd.service 2>/dev/null
in_ct rm /run/systemd/system/quatd.service.d/probe.conf
in_ct systemctl daemon-reload
in_ct systemctl reset-failed quatd.service 2>/dev/null || true

# -- exposure score ------------------------------------------------------------------------
exposure=$(in_ct systemd-analyze security quatd.service --no-pager 2>&1 | sed -n 's/.*Overall exposure level for quatd.service: \([0-9.]*\).*/\1/p')
[ -n "$exposure" ] || fail "systemd-analyze security gave no exposure level"
awk -v e="$exposure" 'BEGIN { exit !(e <= 2.0) }' || fail "exposure $exposure > 2.0"
phase "exposure $exposure"

# -- the programs beside the daemon, each in its own unit ----------------------------------
# Each reaches quatd through the socket unit (activation) under its own user, in quatd's group.
phase "quatd-web, quatd-ros2, quatd-mqtt as services"
journal_of() { in_ct journalctl -u "$1" -b --no-pager -q; }
wait_for_journal() { # UNIT TEXT
  for _ in $(seq 1 300); do journal_of "$1" | grep -qF "$2" && return 0; sleep 0.1; done
  return 1
}
in_ct systemctl start quatd-web.service || fail "quatd-web.service did not start: $(journal_of quatd-web.service | tail -3)"
wait_for_journal quatd-web.service 'watching quatd at /run/quatd/quatd.sock' ||
  fail "quatd-web did not reach quatd: $(journal_of quatd-web.service | tail -3)"
# A request from inside the container, where only loopback exists (IPAddressAllow=localhost).
http() { # REQUEST_HEAD: the reply on stdout, until the server closes or for 3 s (at most 256 KiB)
  # shellcheck disable=SC2016 # $1 is the inner shell's
  in_ct bash -c 'exec 3<>/dev/tcp/127.0.0.1/8080 && printf "%b" "$1" >&3 && exec timeout 3 head -c 262144 <&3' _ "$1" 2>/dev/null || true
}
page=$(http 'GET / HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n')
[[ $page == "HTTP/1.1 200"* && $page == *'id="orientation"'* ]] ||
  fail "quatd-web did not serve its page: $(head -c 200 <<<"$page")"
three=$(http 'GET /three.module.js HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n' | head -c 200)
[[ $three == "HTTP/1.1 200"* ]] || fail "quatd-web did not serve three.js from libjs-three: $(head -c 200 <<<"$three")"
# The page's WebSocket: the server's frames are unmasked text, so its JSON is readable as is.
ws=$(http 'GET / HTTP/1.1\r\nHost: localhost\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: cXVhdGQtYm9vdGVkLXRlc3Q=\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: quatd-web.v1\r\n\r\n' | tr -d '\0')
[[ $ws == "HTTP/1.1 101"* && $ws == *'"type":"orientation"'* ]] ||
  fail "quatd-web's WebSocket carried no orientation: $(head -c 300 <<<"$ws")"
in_ct systemctl start quatd-ros2.service || fail "quatd-ros2.service did not start: $(journal_of quatd-ros2.service | tail -3)"
wait_for_journal quatd-ros2.service 'streaming from quatd at /run/quatd/quatd.sock' ||
  fail "quatd-ros2 did not stream from quatd: $(journal_of quatd-ros2.service | tail -3)"
journal_of quatd-ros2.service | grep -q 'publishing rt/' || fail "quatd-ros2 did not create its DDS topics"
# No broker in the container: quatd-mqtt must keep running and retrying, not fail the unit.
in_ct getent passwd quatd-mqtt >/dev/null || fail "systemd-sysusers did not create the quatd-mqtt user"
in_ct systemctl start quatd-mqtt.service || fail "quatd-mqtt.service did not start: $(journal_of quatd-mqtt.service | tail -3)"
wait_for_journal quatd-mqtt.service 'cannot connect to the broker at localhost:1883' ||
  fail "quatd-mqtt did not report the missing broker: $(journal_of quatd-mqtt.service | tail -3)"
for unit in quatd-web quatd-ros2 quatd-mqtt; do
  [ "$(in_ct systemctl is-active $unit.service)" = active ] || fail "$unit.service is not active: $(journal_of $unit.service | tail -3)"
  score=$(in_ct systemd-analyze security $unit.service --no-pager 2>&1 | sed -n "s/.*Overall exposure level for $unit.service: \([0-9.]*\).*/\1/p")
  [ -n "$score" ] || fail "systemd-analyze security gave no exposure level for $unit"
  awk -v e="$score" 'BEGIN { exit !(e <= 2.0) }' || fail "$unit exposure $score > 2.0"
  phase "$unit exposure $score"
done
in_ct systemctl stop quatd-web.service quatd-ros2.service quatd-mqtt.service quatd.service 2>/dev/null
for unit in quatd-web quatd-ros2 quatd-mqtt; do
  [ "$(in_ct systemctl show -P Result $unit.service)" = success ] || fail "$unit.service did not stop cleanly: $(journal_of $unit.service | tail -3)"
done

# -- the Debian package ------------------------------------------------------------------
phase "the package: apt-get install, enable, start, remove, purge"
in_ct systemctl disable --now quatd.socket quatd.service >/dev/null 2>&1
while read -r f; do rm -f "$root$f"; done <"$work/staged-files"
in_ct systemctl daemon-reload
debname=$(basename "$deb")
# Without the Recommends (python3), which the offline archive does not carry. (No
# --no-download: apt 2.6 then refuses a local .deb; there is no network to download from.)
in_ct env DEBIAN_FRONTEND=noninteractive apt-get install --yes --no-install-recommends \
  --quiet=2 "/root/$debname" \
  >"$work/apt.log" 2>&1 || fail "apt-get install ./$debname: $(tail -5 "$work/apt.log")"
in_ct dpkg -s quatd | grep -q '^Status: install ok installed' || fail "dpkg does not list quatd as installed"
in_ct sed -i 's|^uri = .*|uri = "sim:?chip=mpu6500\&rate=200"|' /etc/quatd/quatd.toml
in_ct systemctl enable --now quatd.socket quatd.service >/dev/null 2>&1 || fail "enable --now the packaged units"
in_ct timeout 60 quatctl status >/dev/null || fail "quatctl status against the packaged service"
wait_for_state active || fail "the packaged service is not active: $(active_state)"
in_ct env DEBIAN_FRONTEND=noninteractive apt-get remove --yes --quiet=2 quatd >>"$work/apt.log" 2>&1 ||
  fail "apt-get remove quatd: $(tail -5 "$work/apt.log")"
[ "$(in_ct systemctl is-active quatd.service)" != active ] || fail "quatd.service still runs after apt-get remove"
[ "$(in_ct systemctl is-active quatd.socket)" != active ] || fail "quatd.socket still listens after apt-get remove"
! in_ct test -e /run/quatd/quatd.sock || fail "the socket file stays after the socket unit stopped"
! in_ct test -e /etc/systemd/system/sockets.target.wants/quatd.socket || fail "quatd.socket is still enabled"
in_ct test -f /etc/quatd/quatd.toml || fail "remove (not purge) deleted the configuration"
in_ct env DEBIAN_FRONTEND=noninteractive apt-get purge --yes --quiet=2 quatd >>"$work/apt.log" 2>&1 ||
  fail "apt-get purge quatd: $(tail -5 "$work/apt.log")"
! in_ct test -e /etc/quatd || fail "/etc/quatd stays after purge"
! in_ct test -e /var/lib/quatd || fail "/var/lib/quatd stays after purge"
! in_ct dpkg -s quatd >/dev/null 2>&1 || fail "quatd still known to dpkg after purge"

phase "all checks passed (boot $boot_s s)"
