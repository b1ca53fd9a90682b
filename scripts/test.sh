#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Quick start, part two: install what is needed, build, and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
cd "${QUATD_BUILD_DIR:-build}"
ctest --output-on-failure -j"$(nproc)" --timeout 300
