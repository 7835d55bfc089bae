#!/usr/bin/env bash
# Runs examples/python/bim_backend.py against a real covplan-server on a loopback port the
# system picks (--listen 127.0.0.1:0, the port read from --port-file).
# Arguments: SERVER_BIN COVPLAN_BIN STUBS_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
server_bin=$1 covplan_bin=$2 stubs=$3 source=$4 work=$5
rm -rf "$work" && mkdir -p "$work"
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
# The backend's project token, issued by the admin command on the server's data directory.
export COVPLAN_TOKEN=$("$server_bin" token create --data-dir "$work/data" --project demo \
  --label "python example" 2>/dev/null)
out=$(/usr/bin/python3 "$source/examples/python/bim_backend.py" --server "127.0.0.1:$port" \
  --stubs "$stubs" --project demo "$source/data/artificial_building.obj")
echo "$out"
grep -q "model READY" <<<"$out"
grep -qE "^plan: [1-9][0-9]* viewpoints" <<<"$out"
