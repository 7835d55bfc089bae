#!/usr/bin/env bash
# covplan-robot simulate against a real covplan-server: a clean mission (every stop recorded
# and confirmed), one with obstacle points in a door (driven around: every stop recorded), and
# one with boxes that wall in the north-west room, checked by the simulator's own navmesh
# (--model): the stops in that room skipped, no reachable stop skipped, exit 0.
# Then the remote CLI commands (health, jobs, sweep) against the same server.
# Arguments: SERVER_BIN COVPLAN_BIN ROBOT_BIN SOURCE_DIR WORK_DIR
set -euo pipefail
server_bin=$1 covplan_bin=$2 robot_bin=$3 source=$4 work=$5
rm -rf "$work" && mkdir -p "$work"
# On port 0: the server writes the port the system picked once it serves (--port-file).
"$server_bin" --listen 127.0.0.1:0 --port-file "$work/ports" --data-dir "$work/data" \
  > "$work/server.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true; wait $server 2>/dev/null || true' EXIT
for _ in $(seq 300); do
  [ -s "$work/ports" ] && break
  kill -0 $server 2>/dev/null || { cat "$work/server.log"; echo "the server exited" >&2; exit 1; }
  sleep 0.1
done
[ -s "$work/ports" ] || { cat "$work/server.log"; echo "the server did not serve" >&2; exit 1; }
port=$(awk '$1 == "grpc" {print $2}' "$work/ports")
addr="127.0.0.1:$port"
# The fleet project's token, from the admin command; the CLI and the robot read $COVPLAN_TOKEN.
export COVPLAN_TOKEN=$("$server_bin" token create --data-dir "$work/data" --project fleet 2>/dev/null)
model=$("$covplan_bin" upload --server "$addr" --project fleet --wait \
  "$source/data/artificial_building.obj" 2>/dev/null | tail -1)
job=$("$covplan_bin" plan "$model" --server "$addr" --start 1.5,1.5,0 -q | awk '{print $2}' | tr -d ':')
"$robot_bin" simulate --server "$addr" --job "$job" --speed 2 --time-scale 200 | tee "$work/clean.txt"
grep -q "^DONE" "$work/clean.txt"
# Every RECORD's data was confirmed back to the server (DATA_RECORDED).
grep -Eq "^DONE: ([0-9]+) recorded, \1 confirmed" "$work/clean.txt"
# A pallet in the west room's door (6, 3) at t = 1 s.
for y in 2.6 2.8 3.0 3.2 3.4; do echo "1.0 6.0 $y 0.5"; done > "$work/scenario.txt"
"$robot_bin" simulate --server "$addr" --job "$job" --speed 2 --time-scale 200 \
  --scenario "$work/scenario.txt" | tee "$work/obstacle.txt"
stops=$(sed -nE 's/^DONE: ([0-9]+) recorded.*/\1/p' "$work/clean.txt")
grep -Eq "^DONE: $stops recorded, $stops confirmed, 0 skipped" "$work/obstacle.txt"
# Boxes in both doors of the north-west room, (3, 6) and (6, 8.8), from the start.
printf 'box 0 3.0 6.0 0 1.2 0.6 1.0\nbox 0 6.0 8.8 0 0.6 1.2 1.0\n' > "$work/boxes.txt"
status=0
"$robot_bin" simulate --server "$addr" --job "$job" --speed 2 --time-scale 200 -q \
  --scenario "$work/boxes.txt" --model "$source/data/artificial_building.obj" \
  --cache "$work/cache" | tee "$work/boxes_out.txt" || status=$?
[ "$status" -eq 0 ]
grep -Eq "^DONE: [0-9]+ recorded, [0-9]+ confirmed, [1-9][0-9]* skipped" "$work/boxes_out.txt"
grep -Eq "^reachable: [0-9]+ of $stops stops with the boxes; 0 skipped of them" \
  "$work/boxes_out.txt"
# Without --model the skips cannot be checked: exit 3.
status=0
"$robot_bin" simulate --server "$addr" --job "$job" --speed 2 --time-scale 200 -q \
  --scenario "$work/boxes.txt" > "$work/boxes_unchecked.txt" || status=$?
[ "$status" -eq 3 ]
# The remote CLI commands on the same server: health, jobs, and a sweep of two minimum rewards
# (a table with one row each).
"$covplan_bin" health --server "$addr" | grep -qx SERVING
"$covplan_bin" jobs --server "$addr" --project fleet | grep -q SUCCEEDED
"$covplan_bin" sweep "$model" --server "$addr" --start 1.5,1.5,0 --min-rewards 50,400 \
  | tee "$work/sweep.txt"
[ "$(grep -cE '^greedy' "$work/sweep.txt")" -eq 2 ]
if "$covplan_bin" health --server 127.0.0.1:1 --timeout 1 >/dev/null 2>&1; then
  echo "health must fail where no server is" >&2; exit 1
fi
# A finished sweep job deleted from the CLI is gone.
sweep_job=$("$covplan_bin" jobs --server "$addr" --project fleet | grep -oE 'projects/fleet/jobs/[A-Za-z0-9_-]+' | tail -1)
"$covplan_bin" job delete "$sweep_job" --server "$addr" | grep -qx "deleted $sweep_job"
if "$covplan_bin" job get "$sweep_job" --server "$addr" >/dev/null 2>&1; then
  echo "a deleted job is still there" >&2; exit 1
fi
