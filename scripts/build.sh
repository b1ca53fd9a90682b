#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Configures and builds quatd into build/ (or $QUATD_BUILD_DIR) with every component, warnings
# as errors (the developers' and CI's build; a plain cmake build only shows them).
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${QUATD_BUILD_DIR:-build}
# The defaults are spelled out so that a tree that scripts/test.sh configured for CI comes back
# to them; arguments override them.
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQUATD_TEST_COMPILE_OPTIONS= \
  -DQUATD_WERROR=ON \
  "$@" >/dev/null
# QUATD_TARGETS="quatd quatctl" builds only those (the quick start builds no tests).
# shellcheck disable=SC2086
cmake --build "$build_dir" -j"$(nproc)" ${QUATD_TARGETS:+--target $QUATD_TARGETS}
