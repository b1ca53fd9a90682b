#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Quick start, part one: install what is needed, build, and fuse the bundled BROAD recording.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
log=data/broad_21_fast_combined_30-60s.csv
echo
echo "== quatctl fuse $log -o build/quickstart-orientation.csv"
build/quatctl/quatctl fuse "$log" -o build/quickstart-orientation.csv
echo
echo "first rows of the output (t,qw,qx,qy,qz):"
grep -v '^#' build/quickstart-orientation.csv | sed -n '2,4p'
