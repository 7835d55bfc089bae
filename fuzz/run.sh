#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (build-fuzz/) and runs each for a while on its seed
# corpus: the importer per format and the bundle decoders.
#   fuzz/run.sh [SECONDS_PER_TARGET (default 60)] [TARGET...]
#   (COVPLAN_FUZZ_SEED: libFuzzer seed, 1;
#   COVPLAN_FUZZ_RUNS=N: stop each target after N executions, e.g. 1000000, or at the time limit;
#   COVPLAN_FUZZ_CHUNK=N: a fresh fuzzer process every N executions (seed + 1 each), since
#   assimp's leaks pile up in one long run (fbx: 43 KB per input, past the 4 GB limit in 10^5);
#   COVPLAN_FUZZ_WORKER=NAME: a second run of the same target beside the first (its own log;
#   give it another COVPLAN_FUZZ_SEED), sharing the corpus at each restart;
#   COVPLAN_FUZZ_LEAKS=0: no leak check after each input, for long runs of the importer targets;
#   COVPLAN_FUZZ_REPLAY=1: no fuzzing, run every input of each target's corpus once, leaks checked)
# Why COVPLAN_FUZZ_LEAKS=0: libFuzzer scans the whole heap for leaks after every input that
# allocates more than it frees, and assimp's readers leak on valid files too (suppressed below),
# so that scan runs after nearly every input and takes 70-97% of the time (stl: 85 inputs/s
# with it, 2,300/s without).
# A long run without it is followed by COVPLAN_FUZZ_REPLAY=1, which checks every input the run
# kept (each one reached code no earlier input had) for leaks outside assimp.
# A crash, leak, out-of-memory or undefined behaviour stops with its input saved under
# build-fuzz/fuzz-artifacts/ and a non-zero exit: make it a regression test (add it to
# tests/data/fuzz/bundle_codec/, read by tests/unit/model/fuzz_regression_test.cc, or to
# tests/data/fuzz/mesh/, read by tests/integration/malformed_requests_test.cc).
# Prints executions per target.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-60}
shift || true
build=$root/build-fuzz
bash "$root/scripts/install-deps.sh" clang libclang-rt-14-dev
all=(obj ply stl gltf glb dae fbx bundle_codec)
targets=("${@:-${all[@]}}")
exe() { [ "$1" = bundle_codec ] && echo covplan_fuzz_bundle_codec || echo "covplan_fuzz_mesh_$1"; }
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCOVPLAN_BUILD_FUZZERS=ON -DCOVPLAN_WERROR="${COVPLAN_WERROR:-OFF}" -DCOVPLAN_BUILD_TESTS=OFF \
  -DCOVPLAN_BUILD_BENCH=OFF >/dev/null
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
  log=$build/fuzz-artifacts/$t${COVPLAN_FUZZ_WORKER:+-$COVPLAN_FUZZ_WORKER}.log
  # -timeout: an input that takes longer is a finding too (the server's conversion time limit
  # covers hangs, but they are reported). Leaks are checked, but for assimp's (lsan.supp).
  want=${COVPLAN_FUZZ_RUNS:--1} chunk=${COVPLAN_FUZZ_CHUNK:-0}
  dirs=("$corpus" "$seed_dir")
  mode=fuzz
  [ "${COVPLAN_FUZZ_LEAKS:-1}" = 0 ] && mode=fuzz-no-leak-check
  if [ "${COVPLAN_FUZZ_REPLAY:-0}" = 1 ]; then
    want=0 chunk=0 dirs=("$corpus") log=$build/fuzz-artifacts/$t-replay.log mode=replay
  fi
  began=$(date +%s) total=0 part=0 result=ok
  deadline=$((began + seconds))
  while :; do
    runs=$want
    if [ "$chunk" -gt 0 ]; then
      runs=$chunk
      [ "$want" -gt 0 ] && [ $((want - total)) -lt "$chunk" ] && runs=$((want - total))
    fi
    rc=0 left=$((deadline - $(date +%s)))
    [ $left -ge 1 ] || left=1  # 0 would be no limit
    "$build/fuzz/$(exe "$t")" -max_total_time=$left -timeout=20 \
      -rss_limit_mb=4096 -max_len=65536 -seed=$((${COVPLAN_FUZZ_SEED:-1} + part)) -runs="$runs" \
      -detect_leaks="${COVPLAN_FUZZ_LEAKS:-1}" -print_final_stats=1 \
      -artifact_prefix="$build/fuzz-artifacts/$t-" "${dirs[@]}" >"$log" 2>&1 || rc=$?
    n=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
    speed=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
    total=$((total + n))
    # libFuzzer exits 72 when interrupted (Ctrl-C): not a finding, but the end of this script.
    if [ $rc = 72 ]; then result=interrupted; elif [ $rc != 0 ]; then result="FINDING (see $log)"; fi
    # One line per run, kept across runs: runs on the same corpus add up (docs/reliability.md).
    printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$(date -u +%FT%TZ)" "$t" "$mode" "$n" "$speed" \
      "$result" >>"$build/fuzz-artifacts/history.tsv"
    [ "$result" = ok ] && [ "$chunk" -gt 0 ] && [ $((deadline - $(date +%s))) -gt 0 ] || break
    [ "$want" -gt 0 ] && [ "$total" -ge "$want" ] && break
    part=$((part + 1))
  done
  printf '%-14s %10s executions %7s/s  %s\n' "$t" "$total" \
    $((total / ($(date +%s) - began + 1))) "$result"
  [ "$result" = interrupted ] && exit 130
  [ "$result" = ok ] || status=1
done
exit $status
