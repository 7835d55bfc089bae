#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds covplan with its tests and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh -DCOVPLAN_BUILD_TESTS=ON -DCOVPLAN_BUILD_BENCH=ON
BUILD_DIR="${COVPLAN_BUILD_DIR:-build}"
cd "$BUILD_DIR"
ctest --output-on-failure --timeout 300 -j "$(nproc)"
