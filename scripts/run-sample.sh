#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds covplan and runs the main job on the bundled
# artificial building (the paper's kind of 183 m² test building). Output in out/sample/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
BUILD_DIR="${COVPLAN_BUILD_DIR:-build}"
"$BUILD_DIR/client/covplan" convert data/artificial_building.obj --out out/sample \
  --cache out/cache
