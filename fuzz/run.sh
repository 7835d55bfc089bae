#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (build-fuzz/) and runs each for a while on its seed
# corpus: the importer per format and the bundle decoders.
#   fuzz/run.sh [SECONDS_PER_TARGET (default 60)] [TARGET...]   (COVPLAN_FUZZ_SEED: libFuzzer seed, 1;
#   COVPLAN_FUZZ_RUNS=N: stop each target after N executions, e.g. 1000000, or at the time limit)
# A crash, leak, out-of-memory or undefined behaviour stops with its input saved under
# build-fuzz/fuzz-artifacts/ and a non-zero exit: make it a regression test
# (tests/unit/model/fuzz_regression_test.cc). Prints executions per target.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
shift || true
build=$root/build-fuzz
bash "$root/scripts/install-deps.sh" clang libclang-rt-14-dev
all=(obj ply stl gltf glb dae fbx ifc bundle_codec)
targets=("${@:-${all[@]}}")
exe() { [ "$1" = bundle_codec ] && echo covplan_fuzz_bundle_codec || echo "covplan_fuzz_mesh_$1"; }
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCOVPLAN_BUILD_FUZZERS=ON -DCOVPLAN_BUILD_TESTS=OFF -DCOVPLAN_BUILD_BENCH=OFF >/dev/null
names=(covplan_fuzz_write_seeds)
for t in "${targets[@]}"; do names+=("$(exe "$t")"); done
cmake --build "$build" --target "${names[@]}" >/dev/null
seeds=$build/fuzz-seeds
[ -d "$seeds/bundle" ] || ASAN_OPTIONS=detect_leaks=0 "$build/fuzz/covplan_fuzz_write_seeds" "$seeds"
mkdir -p "$build/fuzz-artifacts"
export LSAN_OPTIONS=suppressions=$root/fuzz/lsan.supp:print_suppressions=0
status=0
for t in "${targets[@]}"; do
  corpus=$build/fuzz-corpus/$t
  seed_dir=$seeds/$t
  [ "$t" = bundle_codec ] && seed_dir=$seeds/bundle
  mkdir -p "$corpus"
  log=$build/fuzz-artifacts/$t.log
  # -timeout: an input that takes longer is a finding too (the server's conversion time limit
  # covers hangs, but they are reported). Leaks are checked, but for assimp's (lsan.supp).
  if "$build/fuzz/$(exe "$t")" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=4096 \
       -max_len=65536 -seed="${COVPLAN_FUZZ_SEED:-1}" -runs="${COVPLAN_FUZZ_RUNS:--1}" -print_final_stats=1 -artifact_prefix="$build/fuzz-artifacts/$t-" \
       "$corpus" "$seed_dir" >"$log" 2>&1; then
    result=ok
  else
    result="FINDING (see $log)"
    status=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  speed=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  printf '%-14s %10s executions %7s/s  %s\n' "$t" "$runs" "$speed" "$result"
done
exit $status
