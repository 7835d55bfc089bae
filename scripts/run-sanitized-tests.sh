#!/usr/bin/env bash
# Builds covplan with a sanitizer and runs the whole test suite with it:
#   scripts/run-sanitized-tests.sh [address,undefined | thread] [ctest args...]
# Build folders: build-asan (address,undefined), build-tsan (thread). Leaks inside Debian's
# assimp and the caches fontconfig keeps for good are suppressed (fuzz/lsan.supp); undefined behaviour stops the test that hits it.
set -euo pipefail
cd "$(dirname "$0")/.."
sanitizer=${1:-address,undefined}
shift || true
case "$sanitizer" in
  address,undefined) dir=build-asan ;;
  thread) dir=build-tsan ;;
  *) echo "usage: $0 [address,undefined|thread] [ctest args...]" >&2; exit 2 ;;
esac
bash scripts/install-deps.sh
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOVPLAN_SANITIZE="$sanitizer" \
  -DCOVPLAN_WERROR="${COVPLAN_WERROR:-OFF}" -DCOVPLAN_BUILD_TESTS=ON -DCOVPLAN_BUILD_BENCH=OFF >/dev/null
cmake --build "$dir"
export ASAN_OPTIONS=detect_leaks=1
export LSAN_OPTIONS=suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1
export TSAN_OPTIONS="halt_on_error=1 suppressions=$PWD/scripts/tsan.supp"
cd "$dir"
ctest --output-on-failure --timeout 900 -j "$(nproc)" "$@"
