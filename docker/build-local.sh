#!/usr/bin/env bash
# Builds the covplan image with Debian's podman on a machine without a container registry, and
# smoke-tests it: base image from debootstrap (docker/base-image.sh, cached), `podman build`,
# then the container on 127.0.0.1, the sample building uploaded with the host's `covplan`,
# planned, and the plan checked. Podman's storage stays in the work tree (build/podman), its
# settings in docker/containers.conf (runc, explicit ulimits). Cold: 5-10 minutes on 2 cores
# (Debian packages + the Release build); warm: the build is cached.
#
#   docker/build-local.sh [--no-smoke] [--run-tests]
#   env: COVPLAN_BIN (host covplan for the smoke test; default build/client/covplan),
#        COVPLAN_IMAGE (default localhost/covplan:dev), COVPLAN_PODMAN_DIR
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
smoke=1 run_tests=0
for a in "$@"; do
  case "$a" in
    --no-smoke) smoke=0 ;;
    --run-tests) run_tests=1 ;;
    *) echo "usage: $0 [--no-smoke] [--run-tests]" >&2; exit 2 ;;
  esac
done
image=${COVPLAN_IMAGE:-localhost/covplan:dev}

# podman, its OCI runtime and debootstrap from Debian, if missing; catatonit is the init of the
# pod's infra container that `podman kube play` builds (a Recommends, which --no-install-recommends
# leaves out: without it kube play fails "finding pause binary").
need=()
for p in podman runc catatonit debootstrap uidmap podman-compose; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  echo "build-local: installing ${need[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
source "$root/docker/podman-env.sh"

# web-ifc (the IFC reader) and three (the viewer) come into the image from the checkout's
# node_modules: npm inside the build may not trust this machine's registry certificates, the
# host's npm does.
if [ ! -f "$root/node_modules/web-ifc/package.json" ] || [ ! -f "$root/node_modules/three/package.json" ]; then
  echo "build-local: npm ci (web-ifc and three for the image)"
  (cd "$root" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
fi

bash "$root/docker/base-image.sh"
echo "build-local: podman build -> $image"
start=$(date +%s)
$PODMAN build --format docker --network host -f "$root/docker/Dockerfile" \
  --build-arg BASE_IMAGE=localhost/covplan-base:bookworm --build-arg RUN_TESTS=$run_tests \
  -t "$image" "$root" >"$COVPLAN_PODMAN_DIR/build.log" 2>&1 || {
  tail -40 "$COVPLAN_PODMAN_DIR/build.log"; exit 1; }
echo "build-local: built in $(( $(date +%s) - start )) s; $($PODMAN image inspect "$image" --format '{{.Size}}' | awk '{printf "%.0f MB", $1/1e6}')"
[ "$smoke" = 1 ] || exit 0

# Smoke test: the image's own entrypoint and flags, published on 127.0.0.1 only.
covplan=${COVPLAN_BIN:-$root/build/client/covplan}
[ -x "$covplan" ] || { echo "build-local: no host covplan at $covplan (build first)" >&2; exit 1; }
free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
grpc_port=$(free_port) metrics_port=$(free_port)
name=covplan-smoke-$$
volume=covplan-smoke-data-$$
cleanup() {
  $PODMAN rm -f "$name" >/dev/null 2>&1 || true
  $PODMAN volume rm -f "$volume" >/dev/null 2>&1 || true
}
trap cleanup EXIT
# Podman schedules HEALTHCHECKs with systemd timers, which these machines lack: it says so on
# stderr (kept in run.log) and the check is run by hand below.
$PODMAN run -d --name "$name" -v "$volume:/data" -e COVPLAN_SERVER_VIEWER=1 \
  -p "127.0.0.1:$grpc_port:50051" -p "127.0.0.1:$metrics_port:9090" \
  "$image" >/dev/null 2>"$COVPLAN_PODMAN_DIR/run.log" || { cat "$COVPLAN_PODMAN_DIR/run.log"; exit 1; }
addr=127.0.0.1:$grpc_port
for _ in $(seq 60); do
  "$covplan" health --server "$addr" --timeout 1 >/dev/null 2>&1 && break
  sleep 0.5
done
"$covplan" health --server "$addr"
$PODMAN healthcheck run "$name"  # the image's own HEALTHCHECK (covplan health)
echo "build-local: the container's HEALTHCHECK passes"
# The image requires access tokens: issue one with the admin command inside the container.
COVPLAN_TOKEN=$($PODMAN exec "$name" covplan-server token create --project smoke 2>/dev/null)
export COVPLAN_TOKEN
model=$("$covplan" upload --server "$addr" --project smoke --wait "$root/data/artificial_building.obj" | tail -1)
out=$COVPLAN_PODMAN_DIR/smoke-plan
rm -rf "$out"
"$covplan" plan "$model" --server "$addr" --start 1.5,1.5,0 --out "$out" -q
test -s "$out/plan.json"
grep -q '"viewpoints"' "$out/plan.json"
metrics=$(curl -sf "http://127.0.0.1:$metrics_port/metrics")  # not piped to grep -q: curl would fail on the closed pipe
grep -q 'covplan_jobs{state="SUCCEEDED"} 1' <<<"$metrics"
# The viewer: the plan's scene came with it, and the image serves three.js.
test -s "$out/plan.glb"
curl -sf -o /dev/null "http://127.0.0.1:$metrics_port/viewer/assets/three/build/three.module.js"
# The server runs as the non-root user and wrote its store in the volume.
$PODMAN exec "$name" sh -c 'test "$(id -u)" = 10001 && test -s /data/covplan.sqlite'
echo "build-local: smoke test passed ($model planned in the container, plan in $out)"

# docker/compose.yaml with podman-compose: the same image, up, healthy, down.
$PODMAN rm -f "$name" >/dev/null 2>&1
cport=$(free_port) mport=$(free_port)
export COVPLAN_GRPC_PORT=$cport COVPLAN_METRICS_PORT=$mport
compose() { podman-compose -p "covplan-smoke-$$" -f "$root/docker/compose.yaml" "$@"; }
compose up -d >"$COVPLAN_PODMAN_DIR/compose.log" 2>&1 || { cat "$COVPLAN_PODMAN_DIR/compose.log"; exit 1; }
trap 'compose down -v >/dev/null 2>&1 || true; cleanup' EXIT
for _ in $(seq 60); do
  "$covplan" health --server "127.0.0.1:$cport" --timeout 1 >/dev/null 2>&1 && break
  sleep 0.5
done
"$covplan" health --server "127.0.0.1:$cport" >/dev/null
metrics=$(curl -sf "http://127.0.0.1:$mport/metrics")  # not piped to grep -q: curl would fail on the closed pipe
grep -q '^covplan_execution_sessions 0' <<<"$metrics"
echo "build-local: compose stack up and SERVING on 127.0.0.1:$cport"
