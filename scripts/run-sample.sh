#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine, builds covplan and runs the main job, `covplan plan`, on the
# bundled artificial building (the paper's kind of 183 m² test building). Output in out/sample/:
# plan.json, route.ply, plan_storey_0.png, uncovered.ply.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
BUILD_DIR="${COVPLAN_BUILD_DIR:-build}"
"$BUILD_DIR/client/covplan" plan data/artificial_building.obj --start 1.5,1.5,0 \
  --out out/sample --cache out/cache
