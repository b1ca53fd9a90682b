#!/bin/sh
# SPDX-License-Identifier: MIT
# eval-uncertainty.sh [DIR]: the filter's 95 % bounds (quatctl fuse --uncertainty) checked
# against the truth of every BROAD trial in DIR, 6D (--no-mag) and 9D: per trial the fraction
# of movement samples whose inclination (and in 9D heading) error is within its bound, the
# mean bound and the bound-to-RMSE ratio; then the median and the worst trial of each column,
# over all trials and over the halves 01–21 (undisturbed) and 24–36 (disturbed).
# docs/uncertainty.md. Needs a built quatctl ($QUATCTL, else build/quatctl/quatctl).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
case ${1:-} in -*) echo "eval-uncertainty.sh: unknown option $1" >&2; exit 2 ;; esac
dir=${1:-$root/../shared/data/broad}
quatctl=${QUATCTL:-$root/build/quatctl/quatctl}
[ -x "$quatctl" ] || { echo "eval-uncertainty.sh: no quatctl at $quatctl (build it first)" >&2; exit 2; }
ls "$dir"/*.csv >/dev/null 2>&1 || { echo "eval-uncertainty.sh: no trials (*.csv) in $dir" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT INT TERM

for log in "$dir"/*.csv; do
  name=$(basename "$log" .csv)
  "$quatctl" fuse "$log" -o "$tmp/6d.csv" --no-mag --uncertainty -q
  "$quatctl" fuse "$log" -o "$tmp/9d.csv" --uncertainty -q
  printf '%s %s %s\n' "$name" \
    "$("$quatctl" eval "$tmp/6d.csv" "$log" --json --uncertainty)" \
    "$("$quatctl" eval "$tmp/9d.csv" "$log" --json --uncertainty)"
done >"$tmp/results"
python3 - "$tmp/results" <<'PY'
import json, statistics, sys

rows = []
for line in open(sys.argv[1]):
    name, rest = line.split(" ", 1)
    six, nine = rest.strip().split(" ", 1)
    s, n = json.loads(six), json.loads(nine)
    rows.append((name, [
        100 * s["inclination_within95"], s["incl95_mean_deg"] / s["inclination_deg"],
        100 * n["inclination_within95"], n["incl95_mean_deg"] / n["inclination_deg"],
        100 * n["heading_within95"], n["head95_mean_deg"] / n["heading_deg"]],
        [s["inclination_deg"], s["incl95_mean_deg"], n["inclination_deg"], n["incl95_mean_deg"],
         n["heading_deg"], n["head95_mean_deg"]]))

print("columns: % of movement samples within the 95 % bound, and mean bound / RMSE")
print(f"{'trial':<44} {'6D incl %':>9} {'ratio':>6} | {'9D incl %':>9} {'ratio':>6} "
      f"{'9D head %':>9} {'ratio':>6} | RMSE/mean bound deg: 6D incl, 9D incl, 9D head")
for name, v, d in rows:
    print(f"{name:<44} {v[0]:9.1f} {v[1]:6.2f} | {v[2]:9.1f} {v[3]:6.2f} {v[4]:9.1f} {v[5]:6.2f}"
          f" | {d[0]:.2f}/{d[1]:.2f} {d[2]:.2f}/{d[3]:.2f} {d[4]:.2f}/{d[5]:.2f}")

def summary(label, sel):
    if not sel:
        return
    cols = list(zip(*[v for _, v, _ in sel]))
    med = [statistics.median(c) for c in cols]
    # Worst: the fraction farthest outside [90, 99] % (or nearest its edge), the largest ratio.
    def worst_frac(c):
        return max(c, key=lambda x: max(90 - x, x - 99))
    worst = [worst_frac(cols[0]), max(cols[1]), worst_frac(cols[2]), max(cols[3]),
             worst_frac(cols[4]), max(cols[5])]
    ok = [sum(90 <= v[i] <= 99 and v[i + 1] <= 2.5 for _, v, _ in sel) for i in (0, 2, 4)]
    print(f"{'median ' + label:<44} {med[0]:9.1f} {med[1]:6.2f} | {med[2]:9.1f} {med[3]:6.2f}"
          f" {med[4]:9.1f} {med[5]:6.2f}")
    print(f"{'worst ' + label:<44} {worst[0]:9.1f} {worst[1]:6.2f} | {worst[2]:9.1f}"
          f" {worst[3]:6.2f} {worst[4]:9.1f} {worst[5]:6.2f}")
    print(f"{'  trials with 90-99 % and ratio <= 2.5':<44} {ok[0]:9d} {'':6} | {ok[1]:9d} {'':6}"
          f" {ok[2]:9d}   (of {len(sel)})")

summary(f"all ({len(rows)})", rows)
summary("01-21", [r for r in rows if int(r[0][:2]) <= 21])
summary("24-36", [r for r in rows if int(r[0][:2]) >= 24])
PY
