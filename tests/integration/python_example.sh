#!/usr/bin/env bash
# The Python client package (build/python) and examples/python/bim_backend.py against a real
# covplan-server on a loopback port the system picks (--listen 127.0.0.1:0, the port read from
# --port-file): the example run twice on two models prints two plans, and again on the first
# the same job (its request ids come from its input); the package reads error details, lists
# profiles, prints a plan as plan.json has it, and shadows none of grpcio.
# Arguments: SERVER_BIN COVPLAN_BIN CLIENT_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
server_bin=$1 covplan_bin=$2 client=$3 source=$4 work=$5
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
"$covplan_bin" generate storeys --storeys 1 --width 14 --depth 9 -o "$work/hall.obj" > /dev/null

example() {  # model file, plan.json out
  /usr/bin/python3 "$source/examples/python/bim_backend.py" --server "127.0.0.1:$port" \
    --client "$client" --project demo --plan-json "$2" "$1"
}
first=$(example "$source/data/artificial_building.obj" "$work/first.json")
echo "$first"
second=$(example "$work/hall.obj" "$work/second.json")
echo "$second"
again=$(example "$source/data/artificial_building.obj" "$work/again.json")
fail() { echo "FAILED: $*" >&2; exit 1; }
for out in "$first" "$second" "$again"; do
  grep -q "model READY" <<<"$out" || fail "no model READY"
  grep -qE "^plan: [1-9][0-9]* viewpoints" <<<"$out" || fail "no plan"
done
job() { grep -E "^job " <<<"$1"; }
plan() { grep -E "^plan: " <<<"$1"; }
model() { grep -E "^model READY" <<<"$1"; }
[ "$(job "$first")" != "$(job "$second")" ] || fail "two models, one job"
[ "$(model "$first")" != "$(model "$second")" ] || fail "two files, one model"
[ "$(plan "$first")" != "$(plan "$second")" ] || fail "two buildings, the same plan"
[ "$(job "$first")" = "$(job "$again")" ] || fail "the same input made another job"
[ "$(model "$first")" = "$(model "$again")" ] || fail "the same file made another model"
cmp -s "$work/first.json" "$work/again.json" || fail "the same job, another plan"

PYTHONPATH="$client" /usr/bin/python3 - "127.0.0.1:$port" "$work/first.json" "$client" <<'PY'
import json, os, sys
import grpc
from covplan_client import Client, CovplanError, plan_json
address, first_json, client_dir = sys.argv[1:]
assert not os.path.realpath(grpc.__file__).startswith(os.path.realpath(client_dir)), grpc.__file__
client = Client(address, token=os.environ["COVPLAN_TOKEN"])
try:
    client.get_model("garbage")
    sys.exit("a malformed name was accepted")
except CovplanError as e:
    assert e.code == grpc.StatusCode.INVALID_ARGUMENT, e
    assert (e.reason, e.domain, e.fields) == ("MALFORMED_NAME", "covplan.dev", ["name"]), e
try:
    Client(address).get_model("projects/demo/models/m1")
    sys.exit("no token, yet an answer")
except CovplanError as e:
    assert e.reason == "TOKEN_MISSING", e
assert {"spot", "asterix"} <= {p.name for p in client.robot_profiles()}
assert {"vlp16", "camera360"} <= {p.name for p in client.sensor_profiles()}

def same(a, b, path="plan"):  # plan.json as the server wrote it == plan_json(GetPlan)
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), (path, set(a) ^ set(b))
        for k in a: same(a[k], b[k], path + "." + k)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)): same(x, y, "%s[%d]" % (path, i))
    elif isinstance(a, float) or isinstance(b, float):
        assert abs(a - b) <= 1e-6 * max(1.0, abs(a)), (path, a, b)
    else:
        assert a == b, (path, a, b)

models = list(client.list_models("demo", page_size=1))  # two pages of one
assert len(models) == 2, [m.name for m in models]
from covplan.v1 import plan_pb2, service_pb2
job = client.plan(models[0].name, plan_pb2.PlanOptions(seed=1))  # the example's: the same job
assert job.state == service_pb2.Job.SUCCEEDED, job
files = client.get_plan_files(job.name)
same(json.loads(files["plan.json"]), json.loads(plan_json(client.get_plan(job.name))))
same(json.loads(files["plan.json"]), json.load(open(first_json)))
assert client.health() == "SERVING" and client.health("covplan.v1.PlanningService") == "SERVING"
try:
    client.health("covplan.v1.NoSuchService")
    sys.exit("health of a service that is none")
except CovplanError as e:
    assert e.code == grpc.StatusCode.NOT_FOUND, e
jobs = list(client.list_jobs("demo", page_size=1))
assert len(jobs) == 2 and job.name in [j.name for j in jobs], [j.name for j in jobs]
other = next(j for j in jobs if j.name != job.name)
client.delete_job(other.name)
try:
    client.get_job(other.name)
    sys.exit("a deleted job answered")
except CovplanError as e:
    assert e.reason == "JOB_NOT_FOUND", e
print("python client: error details, profiles, paging, plan.json, health and DeleteJob OK")
PY

# A job the server's shutdown ended: the client's plan() with the same request creates it again.
slow_job=$(PYTHONPATH="$client" /usr/bin/python3 - "127.0.0.1:$port" <<'PY'
import os, sys, time
from covplan_client import Client
from covplan.v1 import plan_pb2, service_pb2
client = Client(sys.argv[1], token=os.environ["COVPLAN_TOKEN"])
model = next(iter(client.list_models("demo")))
job = client.plan(model.name, plan_pb2.PlanOptions(candidate_spacing_m=0.12))
for _ in range(600):
    if client.get_job(job.name).state == service_pb2.Job.RUNNING:
        break
    time.sleep(0.05)
print(job.name)
PY
)
kill -TERM $server
wait $server || true
"$server_bin" --listen "127.0.0.1:$port" --port-file "$work/ports2" --data-dir "$work/data" \
  >> "$work/server.log" 2>&1 &
server=$!
for _ in $(seq 300); do [ -s "$work/ports2" ] && break; sleep 0.1; done
[ -s "$work/ports2" ] || { cat "$work/server.log"; echo "the server did not come back" >&2; exit 1; }
PYTHONPATH="$client" /usr/bin/python3 - "127.0.0.1:$port" "$slow_job" <<'PY'
import os, sys
from covplan_client import Client, CovplanError
from covplan.v1 import plan_pb2, service_pb2
client = Client(sys.argv[1], token=os.environ["COVPLAN_TOKEN"])
ended = client.get_job(sys.argv[2])
assert ended.cancel_reason == service_pb2.Job.SERVER_SHUTDOWN, ended
model = next(iter(client.list_models("demo")))
again = client.plan(model.name, plan_pb2.PlanOptions(candidate_spacing_m=0.12))
assert again.name != ended.name and again.state in (service_pb2.Job.QUEUED,
                                                    service_pb2.Job.RUNNING), again
try:
    client.get_job(ended.name)
    sys.exit("the job the shutdown ended is still there")
except CovplanError as e:
    assert e.reason == "JOB_NOT_FOUND", e
client.cancel_job(again.name)
print("python client: a job a shutdown ended is created again")
PY
