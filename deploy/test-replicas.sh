#!/usr/bin/env bash
# Scaling out, in containers (CI's container step, after docker/build-local.sh): PostgreSQL and
# two covplan-server replicas of the image localhost/covplan:dev in one pod (one network
# namespace, as a Kubernetes pod's containers share one), the replicas on one shared data volume,
# PostgreSQL from docker/postgres (Debian's postgresql-15, built here from the same base image).
# With the host's Python client (build/python):
#   1. a token made in one replica's container is accepted by both (one store); the sample
#      building uploaded through replica-a is READY on replica-b;
#   2. four plan jobs created through both replicas run on both;
#   3. `podman kill -s KILL` of the replica running a job: the other one takes the job over once
#      the lease (3 s) has run out and runs it to the end, once (attempt 2); the killed
#      container started again serves again;
#   4. a simulated robot (the host's covplan-robot) drives a plan through a TCP forwarder (the
#      Service's part), replica-a behind it; replica-a is killed with -9 in the middle of the
#      mission and the forwarder sends the robot's reconnection to replica-b: the robot resumes
#      there and records every waypoint once, in order;
#   5. each replica's /metrics names it (covplan_replica_info).
#   deploy/test-replicas.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/docker/podman-env.sh"
$PODMAN image exists localhost/covplan:dev || {
  echo "test-replicas: no image localhost/covplan:dev: run docker/build-local.sh first" >&2; exit 1; }
client=${COVPLAN_PYTHON_CLIENT:-$root/build/python}
[ -f "$client/covplan_client/__init__.py" ] || {
  echo "test-replicas: no Python client in $client (build the project first)" >&2; exit 1; }
if ! $PODMAN image exists localhost/covplan-postgres:dev; then
  echo "test-replicas: podman build -> localhost/covplan-postgres:dev"
  bash "$root/docker/base-image.sh"
  $PODMAN build --format docker --network host -f "$root/docker/postgres/Containerfile" \
    --build-arg BASE_IMAGE=localhost/covplan-base:bookworm -t localhost/covplan-postgres:dev \
    "$root/docker/postgres" >"$COVPLAN_PODMAN_DIR/postgres-build.log" 2>&1 || {
    tail -30 "$COVPLAN_PODMAN_DIR/postgres-build.log"; exit 1; }
fi

free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
pa=$(free_port) pb=$(free_port) ma=$(free_port) mb=$(free_port)
pod=covplan-replicas-$$
password=$(head -c 12 /dev/urandom | od -An -tx1 | tr -d ' \n')
down() {
  $PODMAN pod rm -f "$pod" >/dev/null 2>&1 || true
  $PODMAN volume rm -f "$pod-data" "$pod-pgdata" >/dev/null 2>&1 || true
}
trap down EXIT
$PODMAN pod create --name "$pod" -p "127.0.0.1:$pa:50051" -p "127.0.0.1:$pb:50052" \
  -p "127.0.0.1:$ma:9090" -p "127.0.0.1:$mb:9091" >/dev/null
$PODMAN volume create "$pod-data" >/dev/null
$PODMAN volume create "$pod-pgdata" >/dev/null
$PODMAN run -d --pod "$pod" --name "$pod-postgres" -e POSTGRES_PASSWORD="$password" \
  -v "$pod-pgdata:/var/lib/postgresql/data" localhost/covplan-postgres:dev >/dev/null
for _ in $(seq 120); do
  $PODMAN exec "$pod-postgres" /usr/lib/postgresql/15/bin/pg_isready -h 127.0.0.1 -q && break
  sleep 0.5
done
$PODMAN exec "$pod-postgres" /usr/lib/postgresql/15/bin/pg_isready -h 127.0.0.1 || {
  $PODMAN logs "$pod-postgres"; exit 1; }

replica() {  # name grpc-port metrics-port
  $PODMAN run -d --no-healthcheck --pod "$pod" --name "$pod-$1" \
    -e COVPLAN_SERVER_LISTEN="0.0.0.0:$2" -e COVPLAN_SERVER_METRICS_LISTEN="0.0.0.0:$3" \
    -e COVPLAN_SERVER_STORE="postgresql://covplan@127.0.0.1:5432/covplan?connect_timeout=5" \
    -e PGPASSWORD="$password" -e COVPLAN_SERVER_REPLICA_ID="$1" \
    -e COVPLAN_SERVER_JOB_LEASE_SECONDS=3 -e COVPLAN_SERVER_WORKERS=1 \
    -v "$pod-data:/data" localhost/covplan:dev >/dev/null
}
replica replica-a 50051 9090
replica replica-b 50052 9091
token=$($PODMAN exec "$pod-replica-a" covplan-server token create --project replicas 2>"$COVPLAN_PODMAN_DIR/token.err") || {
  cat "$COVPLAN_PODMAN_DIR/token.err" >&2; exit 1; }

work=$(mktemp -d)
trap 'down; rm -rf "$work"' EXIT
PYTHONPATH="$client" /usr/bin/python3 - "127.0.0.1:$pa" "127.0.0.1:$pb" "$token" "$pod" \
  "$root/data/artificial_building.obj" "$PODMAN" "$work" <<'PY'
import subprocess, sys, time
from covplan_client import Client
from covplan.v1 import plan_pb2, service_pb2

addr_a, addr_b, token, pod, building, podman, work = sys.argv[1:8]
clients = {"replica-a": Client(addr_a, token), "replica-b": Client(addr_b, token)}
a, b = clients["replica-a"], clients["replica-b"]
for c in (a, b):
    for _ in range(120):
        try:
            if c.health() == "SERVING":
                break
        except Exception:
            pass
        time.sleep(0.5)
    assert c.health() == "SERVING"

def slow(seed, spacing=0.2):
    o = plan_pb2.PlanOptions(seed=seed, selector="greedy", candidate_spacing_m=spacing)
    o.start.x, o.start.y = 1.5, 1.5
    return o

def last(client, name):
    job = None
    for job in client.watch(name, 600):
        pass
    return job

model = a.upload("replicas", building, wait=True)
assert b.get_model(model.name).state == service_pb2.Model.READY, "one store, one bundle folder"

jobs = [(a if i % 2 == 0 else b).plan(model.name, slow(i)) for i in range(4)]
ran_on = set()
for i, j in enumerate(jobs):
    done = last(b if i % 2 == 0 else a, j.name)
    assert done.state == service_pb2.Job.SUCCEEDED, done.error
    assert done.attempt == 1
    ran_on.add(done.replica)
assert ran_on == {"replica-a", "replica-b"}, ran_on
print("test-replicas: four jobs ran on", sorted(ran_on))
with open(work + "/mission", "w") as f:  # a planned job for the robot, and its stop count
    f.write("%s %d\n" % (jobs[0].name, len(a.get_plan(jobs[0].name).viewpoints)))

victim = a.plan(model.name, slow(9, 0.15))  # some 8 s: still running when its replica dies
for _ in range(3000):
    job = b.get_job(victim.name)
    if job.state == service_pb2.Job.RUNNING and job.stage != "loading model":
        break
    time.sleep(0.01)
assert job.state == service_pb2.Job.RUNNING
dead = job.replica
survivor = "replica-b" if dead == "replica-a" else "replica-a"
subprocess.run([podman, "kill", "-s", "KILL", pod + "-" + dead], check=True,
               stdout=subprocess.DEVNULL)
killed_ms = time.time() * 1000
taken = last(clients[survivor], victim.name)
assert taken.state == service_pb2.Job.SUCCEEDED, taken.error
assert taken.attempt == 2 and taken.taken_over_from == dead and taken.replica == survivor, taken
clients[survivor].get_plan(victim.name)
print("test-replicas: kill -9 of %s: its job taken over by %s after %.2f s (lease 3 s), done "
      "%.2f s after the kill" % (dead, survivor, (taken.start_time_unix_ms - killed_ms) / 1000,
                                 (taken.end_time_unix_ms - killed_ms) / 1000))
PY
dead=$($PODMAN ps -a --filter "name=$pod-replica" --filter status=exited --format '{{.Names}}' | head -1)
[ -n "$dead" ] || { echo "test-replicas: no killed replica container" >&2; exit 1; }
$PODMAN start "$dead" >/dev/null
port=$pa; [ "$dead" = "$pod-replica-b" ] && port=$pb
for _ in $(seq 120); do
  "$root/build/client/covplan" health --server "127.0.0.1:$port" --timeout 1 >/dev/null 2>&1 && break
  sleep 0.5
done
"$root/build/client/covplan" health --server "127.0.0.1:$port" >/dev/null
# 4. A robot behind a forwarder; its replica killed during the mission.
read -r mission stops <"$work/mission"
echo "$pa" >"$work/target"
/usr/bin/python3 - "$work/target" "$work/forwarder.port" <<'PY' &
# A TCP forwarder: each new connection to the port goes to 127.0.0.1:<the port in the target
# file>; when the file changes, the open connections are cut (their replica is gone).
import os, socket, sys, threading, time
target_file, port_file = sys.argv[1:3]
listener = socket.socket()
listener.bind(("127.0.0.1", 0))
listener.listen(64)
open(port_file + ".tmp", "w").write(str(listener.getsockname()[1]))
os.rename(port_file + ".tmp", port_file)
open_socks, lock = set(), threading.Lock()
def target():
    return int(open(target_file).read())
def pump(src, dst):
    try:
        while True:
            data = src.recv(65536)
            if not data:
                break
            dst.sendall(data)
    except OSError:
        pass
    for s in (src, dst):
        try:
            s.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
def watch():
    last = target()
    while True:
        time.sleep(0.1)
        now = target()
        if now != last:
            last = now
            with lock:
                for s in list(open_socks):
                    try:
                        s.shutdown(socket.SHUT_RDWR)
                    except OSError:
                        pass
threading.Thread(target=watch, daemon=True).start()
while True:
    client, _ = listener.accept()
    try:
        server = socket.create_connection(("127.0.0.1", target()))
    except OSError:
        client.close()
        continue
    with lock:
        open_socks.update((client, server))
    threading.Thread(target=pump, args=(client, server), daemon=True).start()
    threading.Thread(target=pump, args=(server, client), daemon=True).start()
PY
forwarder=$! robot=""
trap 'kill $forwarder $robot 2>/dev/null || true; down; rm -rf "$work"' EXIT
for _ in $(seq 50); do [ -s "$work/forwarder.port" ] && break; sleep 0.1; done
# (Line-buffered: the test watches its output for the first RECORD.)
COVPLAN_TOKEN=$token timeout 300 stdbuf -oL "$root/build/client/covplan-robot" simulate \
  --server "127.0.0.1:$(cat "$work/forwarder.port")" --job "$mission" --time-scale 4 \
  >"$work/robot.log" 2>&1 &
robot=$!
for _ in $(seq 1200); do grep -q " RECORD " "$work/robot.log" && break; sleep 0.05; done
grep -q " RECORD " "$work/robot.log" || { cat "$work/robot.log"; exit 1; }
echo "$pb" >"$work/target"  # reconnections go to replica-b
$PODMAN kill -s KILL "$pod-replica-a" >/dev/null
wait $robot || { echo "test-replicas: the robot did not finish:"; cat "$work/robot.log"; exit 1; }
recorded=$(awk '{for (i = 1; i < NF; i++) if ($i == "RECORD" && $(i + 1) == "waypoint")
                 printf "%s ", $(i + 2)}' "$work/robot.log")
want=$(seq -s ' ' 0 $((stops - 1)))
[ "$recorded" = "$want " ] || {
  echo "test-replicas: the robot recorded '$recorded', not every waypoint once in order ('$want')"
  cat "$work/robot.log"; exit 1; }
grep -q "^DONE" "$work/robot.log" || { echo "test-replicas: the robot did not say DONE:"; cat "$work/robot.log"; exit 1; }
$PODMAN logs "$pod-replica-b" 2>&1 | grep -q "resumed from the job store" || {
  echo "test-replicas: replica-b did not resume the robot's session; the replicas' session logs:" >&2
  $PODMAN logs "$pod-replica-a" 2>&1 | grep -i session | tail -5
  $PODMAN logs "$pod-replica-b" 2>&1 | grep -i session | tail -5
  exit 1; }
echo "test-replicas: replica-a killed during a mission: the robot resumed on replica-b and recorded all $stops stops once, in order"
$PODMAN start "$pod-replica-a" >/dev/null
for _ in $(seq 120); do
  "$root/build/client/covplan" health --server "127.0.0.1:$pa" --timeout 1 >/dev/null 2>&1 && break
  sleep 0.5
done

# 5. Metrics.
for m in "$ma:replica-a" "$mb:replica-b"; do
  metrics=$(curl -sf "http://127.0.0.1:${m%%:*}/metrics")
  grep -q "covplan_replica_info{replica=\"${m#*:}\",store=\"postgres\"} 1" <<<"$metrics" || {
    echo "test-replicas: ${m#*:}'s metrics do not name it" >&2; exit 1; }
done
echo "test-replicas: the killed replica serves again; both replicas' metrics name them; passed"
