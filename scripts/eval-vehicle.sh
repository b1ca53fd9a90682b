#!/bin/sh
# SPDX-License-Identifier: MIT
# eval-vehicle.sh [--duration S] [--seeds "1 2 3 4 5"] [--set KEY=VALUE]...: simulate the
# ground-vehicle profile (quatctl simulate --motion vehicle, 6D, default sensor noise) for
# each seed and fuse it four ways: the plain filter, vehicle mode without the speed
# (--vehicle --no-aid), the plain filter with the log's true speed, and vehicle mode with it. Prints the inclination
# (tilt) error per seed, RMS and max in degrees, and the means (docs/vehicle.md). --set is
# passed to quatctl simulate (e.g. --set lap_s=40 for harder driving). Needs a built quatctl
# ($QUATCTL, else build/quatctl/quatctl).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
quatctl=${QUATCTL:-$root/build/quatctl/quatctl}
duration=300
seeds="1 2 3 4 5"
sets=
while [ $# -gt 0 ]; do
  case $1 in
    --duration) duration=${2:?--duration needs seconds}; shift 2 ;;
    --seeds) seeds=${2:?--seeds needs a list}; shift 2 ;;
    --set) sets="$sets --set ${2:?--set needs KEY=VALUE}"; shift 2 ;;
    *) echo "eval-vehicle.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -x "$quatctl" ] || { echo "eval-vehicle.sh: no quatctl at $quatctl (build it first)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM

tilt() { # fuse options...: "rms max" of the inclination error
  "$quatctl" fuse "$tmp/car.csv" -o "$tmp/q.csv" --no-mag -q "$@"
  "$quatctl" eval "$tmp/q.csv" "$tmp/car.csv" --json |
    python3 -c 'import json, sys; j = json.load(sys.stdin); print(j["inclination_deg"], j["inclination_max_deg"])'
}

printf '%-6s | %16s | %16s | %16s | %16s\n' "" "plain filter" "vehicle mode" "speed aiding" \
  "vehicle + speed"
printf '%-6s | %7s %8s | %7s %8s | %7s %8s | %7s %8s\n' seed rms max rms max rms max rms max
for seed in $seeds; do
  # shellcheck disable=SC2086 # $sets is a list of options
  "$quatctl" simulate --motion vehicle --duration "$duration" --seed "$seed" --no-mag -q \
    $sets -o "$tmp/car.csv"
  set -- $(tilt --no-aid) $(tilt --vehicle --no-aid) $(tilt) $(tilt --vehicle)
  printf '%-6s | %7.3f %8.3f | %7.3f %8.3f | %7.3f %8.3f | %7.3f %8.3f\n' "$seed" "$@"
done | tee "$tmp/table"
awk '{ for (i = 3; i <= 13; i++) s[i] += $i; n++ }
     END { printf "%-6s | %7.3f %8.3f | %7.3f %8.3f | %7.3f %8.3f | %7.3f %8.3f\n", "mean",
           s[3]/n, s[4]/n, s[6]/n, s[7]/n, s[9]/n, s[10]/n, s[12]/n, s[13]/n }' "$tmp/table"
