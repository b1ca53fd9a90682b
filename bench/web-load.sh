#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# quatd-web's update rate and CPU at 1 kHz input with 10 WebSocket page clients and one headless
# Chromium showing the page (bench/web_load.py; docs/web.md "Tests and figures").
# Usage: bench/web-load.sh [BUILD_DIR]   (WEB_BENCH_CLIENTS, WEB_BENCH_SECONDS, WEB_BENCH_INPUT_HZ,
#        QUATD_CHROMIUM_WINDOW=W,H: the page size, 1280,800 by default; QUATD_CHROMIUM_FLAGS: more
#        Chromium flags, e.g. --disable-gpu-compositing)
set -euo pipefail
source_dir=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${1:-$source_dir/build}
export QUATD_SOURCE_DIR=$source_dir QUATD_PATH=$build_dir/daemon/quatd \
       QUATD_WEB_PATH=$build_dir/web/quatd-web PYTHONDONTWRITEBYTECODE=1
QUATD_CHROMIUM=${QUATD_CHROMIUM:-$(command -v chromium || true)}
export QUATD_CHROMIUM
exec /usr/bin/python3 "$source_dir/bench/web_load.py"
