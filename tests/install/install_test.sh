#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs the build into a temporary prefix, checks the layout, then builds the examples
# against the installed CMake package and runs one.
set -euo pipefail
build_dir=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
for f in bin/quatctl lib/cmake/quatd/quatdConfig.cmake include/quatd/fusion/quaternion.hpp \
         share/doc/quatd/README.md; do
  [ -e "$work/prefix/$f" ] || { echo "missing from the install: $f"; exit 1; }
done
cmake -S "$source_dir/examples" -B "$work/examples" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/examples" >/dev/null
out=$("$work/examples/fuse_log/fuse_log" "$source_dir/data/broad_21_fast_combined_30-60s.csv")
echo "$out" | tail -2
echo "$out" | grep -q '^8571 samples$'
