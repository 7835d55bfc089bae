#!/usr/bin/env bash
# Tests the Kubernetes manifests for real on one machine:
#   1. offline schema check of every complete manifest (deploy/base, and each overlay rendered
#      by `kubectl kustomize` where kubectl is installed) with npm's kubernetes-models;
#   2. `podman kube play` of the base ConfigMap, PersistentVolumeClaim and Deployment, with the
#      image built by docker/build-local.sh: the server comes up, the host's `covplan` uploads
#      the sample building through 127.0.0.1 and plans it, and the plan comes back.
# The pod's two ports are published on 127.0.0.1 and free ports (hostIP/hostPort added to a
# copy of the Deployment); its arguments, ConfigMap and probes are the base's.
#   deploy/test-kube-play.sh [--schema-only]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${COVPLAN_KUBE_WORK:-$root/build/kube-play}
mkdir -p "$work"

# 1. Schema check.
schema=$work/schema-check
mkdir -p "$schema"
cp "$root/deploy/schema-check/package.json" "$root/deploy/schema-check/package-lock.json" \
   "$root/deploy/schema-check/validate.mjs" "$schema/"
(cd "$schema" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
files=("$root"/deploy/base/*.yaml)
if command -v kubectl >/dev/null; then
  for overlay in "$root"/deploy/overlays/*/; do
    name=$(basename "$overlay")
    kubectl kustomize "$overlay" >"$work/rendered-$name.yaml"
    files+=("$work/rendered-$name.yaml")
  done
  kubectl kustomize "$root/deploy/base" >"$work/rendered-base.yaml"
  files+=("$work/rendered-base.yaml")
else
  echo "test-kube-play: no kubectl here: overlays not rendered, base files checked as they are"
fi
node "$schema/validate.mjs" "${files[@]}"
[ "${1:-}" = "--schema-only" ] && exit 0

# 2. podman kube play.
source "$root/docker/podman-env.sh"
$PODMAN image exists localhost/covplan:dev || {
  echo "test-kube-play: no image localhost/covplan:dev: run docker/build-local.sh first" >&2; exit 1; }
covplan=${COVPLAN_BIN:-$root/build/client/covplan}
free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
grpc_port=$(free_port) metrics_port=$(free_port)
# The base Deployment with its two ports published on 127.0.0.1 (hostIP/hostPort), as a
# kind-of-node would; everything else as it is.
(cd "$schema" && node --input-type=module -e '
  import { readFileSync, writeFileSync } from "node:fs";
  import { parse, stringify } from "yaml";
  const [src, out, grpc, metrics] = process.argv.slice(1);
  const d = parse(readFileSync(src, "utf8"));
  for (const p of d.spec.template.spec.containers[0].ports) {
    p.hostIP = "127.0.0.1";
    p.hostPort = Number(p.name === "grpc" ? grpc : metrics);
  }
  writeFileSync(out, stringify(d));
' "$root/deploy/base/deployment.yaml" "$work/deployment-local.yaml" "$grpc_port" "$metrics_port")
cat "$root/deploy/base/pvc.yaml" <(echo "---") "$work/deployment-local.yaml" >"$work/play.yaml"
down() { $PODMAN kube down "$work/play.yaml" >/dev/null 2>&1 || true
         $PODMAN volume rm -f covplan-data >/dev/null 2>&1 || true; }
down
trap down EXIT
$PODMAN kube play --configmap "$root/deploy/base/configmap.yaml" "$work/play.yaml"
addr=127.0.0.1:$grpc_port
for _ in $(seq 60); do
  "$covplan" health --server "$addr" --timeout 1 >/dev/null 2>&1 && break
  sleep 0.5
done
"$covplan" health --server "$addr" || { $PODMAN pod logs "$($PODMAN pod ps -q | head -1)" || true; exit 1; }
# The pod requires access tokens: issue one with the admin command in its container.
container=$($PODMAN ps --format '{{.Names}}' | grep -- '-covplan-server$' | head -1)
COVPLAN_TOKEN=$($PODMAN exec "$container" covplan-server token create --project kube 2>/dev/null)
export COVPLAN_TOKEN
model=$("$covplan" upload --server "$addr" --project kube --wait "$root/data/artificial_building.obj" | tail -1)
rm -rf "$work/plan"
"$covplan" plan "$model" --server "$addr" --start 1.5,1.5,0 --out "$work/plan" -q
grep -q '"viewpoints"' "$work/plan/plan.json"
metrics=$(curl -sf "http://127.0.0.1:$metrics_port/metrics")  # not piped to grep -q: curl would fail on the closed pipe
grep -q 'covplan_jobs{state="SUCCEEDED"} 1' <<<"$metrics"
echo "test-kube-play: the pod from deploy/base served a plan of $model"
