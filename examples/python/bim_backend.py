#!/usr/bin/python3
"""A BIM platform backend talking to covplan-server: upload a model, wait for its conversion,
plan, poll the job, fetch the plan. Uses Debian's python3-grpcio and the stubs the build
generates (build/python, passed as --stubs).

  /usr/bin/python3 examples/python/bim_backend.py --server 127.0.0.1:50051 \
      --stubs build/python --project demo data/artificial_building.obj
"""
import argparse
import hashlib
import os
import sys
import time


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--stubs", required=True, help="folder with the generated *_pb2 modules")
    parser.add_argument("--project", default="demo")
    parser.add_argument("--timeout", type=float, default=300.0)
    parser.add_argument("--token", default=os.environ.get("COVPLAN_TOKEN", ""),
                        help="the project's access token (default: $COVPLAN_TOKEN)")
    parser.add_argument("model")
    args = parser.parse_args()
    sys.path.insert(0, args.stubs)
    import grpc
    from covplan.v1 import plan_pb2, service_pb2, service_pb2_grpc

    channel = grpc.insecure_channel(args.server)
    # The project token goes with every call as `authorization: Bearer` metadata.
    md = [("authorization", "Bearer " + args.token)] if args.token else []
    models = service_pb2_grpc.ModelServiceStub(channel)
    planning = service_pb2_grpc.PlanningServiceStub(channel)

    data = open(args.model, "rb").read()

    def chunks():
        yield service_pb2.UploadModelRequest(header=service_pb2.UploadHeader(
            project_id=args.project, file_name=os.path.basename(args.model),
            size_bytes=len(data), sha256=hashlib.sha256(data).hexdigest()))
        for i in range(0, len(data), 1 << 20):
            yield service_pb2.UploadModelRequest(chunk=data[i:i + (1 << 20)])

    model = models.UploadModel(chunks(), timeout=60, metadata=md)
    print("uploaded", model.name)
    deadline = time.time() + args.timeout
    while model.state not in (service_pb2.Model.READY, service_pb2.Model.FAILED):
        if time.time() > deadline:
            sys.exit("conversion did not finish in time")
        time.sleep(0.2)
        model = models.GetModel(service_pb2.GetModelRequest(name=model.name), timeout=10, metadata=md)
    if model.state == service_pb2.Model.FAILED:
        sys.exit("conversion failed: " + model.failure_reason)
    print("model READY:", model.stats.target_point_count, "targets")

    options = plan_pb2.PlanOptions(seed=1)
    options.start.x, options.start.y = 1.5, 1.5
    job = planning.CreatePlanJob(service_pb2.CreatePlanJobRequest(
        model=model.name, options=options, request_id="example-1"), timeout=10, metadata=md)
    while job.state in (service_pb2.Job.QUEUED, service_pb2.Job.RUNNING):
        if time.time() > deadline:
            sys.exit("planning did not finish in time")
        time.sleep(0.2)
        job = planning.GetJob(service_pb2.GetJobRequest(name=job.name), timeout=10, metadata=md)
        print("  %-10s %-12s %3.0f %%" % (service_pb2.Job.State.Name(job.state), job.stage,
                                          100 * job.fraction_done))
    if job.state != service_pb2.Job.SUCCEEDED:
        sys.exit("job %s: %s" % (service_pb2.Job.State.Name(job.state), job.error))
    plan = planning.GetPlan(service_pb2.GetPlanRequest(job=job.name), timeout=30, metadata=md)
    print("plan: %d viewpoints, %.1f m, coverage %.1f %%" % (
        plan.metrics.viewpoint_count, plan.metrics.path_length_m,
        100 * plan.metrics.coverage_ratio))


if __name__ == "__main__":
    main()
