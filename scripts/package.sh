#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds the Debian package: a separate build with prefix /usr (so the configuration goes to
# /etc/quatd and the units to /usr/lib/systemd/system), without tests and benchmarks, then
# cpack -G DEB. Prints the package's file list.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${QUATD_PACKAGE_DIR:-build-deb}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_INSTALL_PREFIX=/usr \
  -DQUATD_BUILD_TESTS=OFF -DQUATD_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build_dir" -j"$(nproc)"
(cd "$build_dir" && cpack -G DEB)
deb=$(ls -t "$build_dir"/quatd_*.deb | head -1)
dpkg-deb -c "$deb"
echo "package: $deb   (install: sudo apt install ./$deb)"
