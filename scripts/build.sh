#!/usr/bin/env bash
# Configures (Release, Ninja) and builds covplan into build/ (or $COVPLAN_BUILD_DIR).
# COVPLAN_WERROR=ON makes warnings errors (CI sets it).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${COVPLAN_BUILD_DIR:-build}"
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCOVPLAN_WERROR="${COVPLAN_WERROR:-OFF}" "$@" >/dev/null
ninja -C "$BUILD_DIR"
