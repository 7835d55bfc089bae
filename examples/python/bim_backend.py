#!/usr/bin/python3
"""A BIM platform backend talking to covplan-server: upload a model, wait for its conversion,
plan, watch the job, fetch the plan. Uses Debian's python3-grpcio and the client package the
build makes (build/python: covplan_client and the generated covplan.v1 modules).

  /usr/bin/python3 examples/python/bim_backend.py --server 127.0.0.1:50051 \
      --client build/python --project demo data/artificial_building.obj

Its request ids come from its input (the file's bytes, the options), so running it again on the
same file returns the same model and job, and on another file plans that one.
"""
import argparse
import os
import sys


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--client", required=True,
                        help="folder with the covplan_client package (build/python)")
    parser.add_argument("--project", default="demo")
    parser.add_argument("--timeout", type=float, default=300.0)
    parser.add_argument("--token", default=os.environ.get("COVPLAN_TOKEN", ""),
                        help="the project's access token (default: $COVPLAN_TOKEN)")
    parser.add_argument("--plan-json", help="write the plan here, as plan.json has it")
    parser.add_argument("model")
    args = parser.parse_args()
    sys.path.insert(0, args.client)
    from covplan.v1 import plan_pb2, service_pb2
    from covplan_client import Client, CovplanError, plan_json

    client = Client(args.server, token=args.token)
    try:
        model = client.upload(args.project, args.model, wait=True, timeout_s=args.timeout)
        print("model READY:", model.name, model.stats.target_point_count, "targets")
        options = plan_pb2.PlanOptions(seed=1)
        job = client.plan(model.name, options)  # request_id from model and options
        print("job", job.name)
        for state in client.watch(job.name, timeout_s=args.timeout):
            print("  %-10s %-12s %3.0f %%" % (service_pb2.Job.State.Name(state.state),
                                              state.stage, 100 * state.fraction_done))
            job = state
        if job.state != service_pb2.Job.SUCCEEDED:
            sys.exit("job %s: %s" % (service_pb2.Job.State.Name(job.state), job.error))
        plan = client.get_plan(job.name)
    except CovplanError as e:  # the reason and the fields at fault, from the error's details
        sys.exit("covplan: %s (reason %s, fields %s)" % (e.message, e.reason, e.fields))
    print("plan: %d viewpoints, %.1f m, coverage %.1f %% of what the robot can see" % (
        plan.metrics.viewpoint_count, plan.metrics.path_length_m,
        100 * plan.metrics.observable_coverage_ratio))
    if args.plan_json:
        with open(args.plan_json, "w") as f:
            f.write(plan_json(plan))


if __name__ == "__main__":
    main()
