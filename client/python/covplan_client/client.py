"""A thin client of covplan-server for BIM backends.

    from covplan_client import Client, request_id_for
    client = Client("127.0.0.1:50051", token=os.environ["COVPLAN_TOKEN"])
    model = client.upload("demo", "building.ifc", wait=True)
    job = client.plan(model.name, options, request_id=request_id_for(model.name, options))
    for state in client.watch(job.name): ...
    plan = client.get_plan(job.name)

Every call sends the project token as `authorization: Bearer` metadata. Errors raise
CovplanError with the server's google.rpc details: `code` (a grpc.StatusCode), `reason`
(docs/api.md lists them), `fields` (the request fields at fault) and `metadata`.

Retries are safe: `upload` sends a request_id derived from the project, the file's bytes and its
conversion fields unless given one, `plan` a request_id derived from the model and the options
(request_id_for), so running the same backend twice returns the same model and job, and another
input another.
"""
import hashlib
import os
import time

import grpc
from google.protobuf import json_format

from covplan.v1 import plan_pb2, service_pb2, service_pb2_grpc

try:  # googleapis-common-protos, when installed; else the copy built beside this package
    from google.rpc import error_details_pb2, status_pb2
except ImportError:  # pragma: no cover - depends on the machine
    from covplan_client._googleapis.google.rpc import error_details_pb2, status_pb2
# grpc.health.v1's messages, built inside this package (a top-level grpc/ would shadow grpcio's).
from covplan_client._health.grpc.health.v1 import health_pb2
from google.protobuf.message import DecodeError

_CHUNK = 1 << 20
_ABORTED = 10  # google.rpc.Code: a job the server restarted under ("server restarted ...")


class CovplanError(Exception):
    """An error answer of the service, with its google.rpc details."""

    def __init__(self, rpc_error):
        self.code = rpc_error.code()
        self.message = rpc_error.details() or ""
        self.reason, self.domain, self.metadata, self.fields = "", "", {}, []
        for key, value in (rpc_error.trailing_metadata() or ()):
            if key != "grpc-status-details-bin":
                continue
            try:
                status = status_pb2.Status.FromString(value)
            except DecodeError:  # details that do not parse: the code and message stand
                continue
            for detail in status.details:
                info = error_details_pb2.ErrorInfo()
                bad = error_details_pb2.BadRequest()
                if detail.Unpack(info):
                    self.reason, self.domain = info.reason, info.domain
                    self.metadata = dict(info.metadata)
                elif detail.Unpack(bad):
                    self.fields = [v.field for v in bad.field_violations]
        super().__init__("%s %s: %s" % (self.code.name, self.reason, self.message))


class ConversionFailed(RuntimeError):
    """The model's conversion FAILED; `model.failure_reason` says why."""

    def __init__(self, model):
        self.model = model
        super().__init__("model %s FAILED: %s" % (model.name, model.failure_reason))


def plan_json(plan):
    """The plan as plan.json has it (docs/plan-json.md): proto field names and every field, zeros
    too (MessageToJson's defaults drop them)."""
    try:
        return json_format.MessageToJson(plan, including_default_value_fields=True,
                                         preserving_proto_field_name=True, indent=2)
    except TypeError:  # protobuf >= 5.26 renamed the option
        return json_format.MessageToJson(plan, always_print_fields_with_no_presence=True,
                                         preserving_proto_field_name=True, indent=2)


def request_id_for(*parts):
    """A request_id that names its content: the same parts give the same id (a retry), other
    parts another. Messages are hashed by their deterministic serialisation."""
    h = hashlib.sha256()
    for part in parts:
        if hasattr(part, "SerializeToString"):
            part = part.SerializeToString(deterministic=True)
        elif isinstance(part, str):
            part = part.encode("utf-8")
        h.update(hashlib.sha256(part).digest())
    return "py-" + h.hexdigest()[:40]


class Client:
    """One channel to a covplan server. `credentials`: grpc.ssl_channel_credentials(...) for TLS
    (None: plaintext, for loopback)."""

    def __init__(self, address, token="", credentials=None, timeout_s=60.0):
        self.channel = (grpc.secure_channel(address, credentials) if credentials
                        else grpc.insecure_channel(address))
        self.models = service_pb2_grpc.ModelServiceStub(self.channel)
        self.planning = service_pb2_grpc.PlanningServiceStub(self.channel)
        self.profiles = service_pb2_grpc.ProfileServiceStub(self.channel)
        self.metadata = [("authorization", "Bearer " + token)] if token else []
        self.timeout_s = timeout_s

    def _call(self, method, request, timeout_s=None):
        try:
            return method(request, timeout=timeout_s or self.timeout_s, metadata=self.metadata)
        except grpc.RpcError as e:
            raise CovplanError(e) from None

    # ---- models ----------------------------------------------------------------------------

    def upload(self, project, path, request_id=None, wait=False, timeout_s=600.0, **header):
        """Uploads the file (header fields such as robot=, doors= as keywords) and returns the
        model; with wait=True once it is READY (a FAILED one raises ConversionFailed)."""
        with open(path, "rb") as f:
            data = f.read()
        digest = hashlib.sha256(data).hexdigest()
        h = service_pb2.UploadHeader(project_id=project, file_name=os.path.basename(path),
                                     size_bytes=len(data), sha256=digest, **header)
        h.request_id = request_id or request_id_for(project, digest, h)

        def messages():
            yield service_pb2.UploadModelRequest(header=h)
            for i in range(0, len(data), _CHUNK):
                yield service_pb2.UploadModelRequest(chunk=data[i:i + _CHUNK])

        model = self._call(self.models.UploadModel, messages(), timeout_s)
        return self.wait_for_model(model.name, timeout_s) if wait else model

    def get_model(self, name):
        return self._call(self.models.GetModel, service_pb2.GetModelRequest(name=name))

    def wait_for_model(self, name, timeout_s=600.0):
        deadline = time.time() + timeout_s
        model = self.get_model(name)
        while model.state not in (service_pb2.Model.READY, service_pb2.Model.FAILED):
            if time.time() > deadline:
                raise TimeoutError("model %s still %s after %.0f s" % (
                    name, service_pb2.Model.State.Name(model.state), timeout_s))
            time.sleep(0.2)
            model = self.get_model(name)
        if model.state == service_pb2.Model.FAILED:
            raise ConversionFailed(model)
        return model

    def delete_model(self, name):
        self._call(self.models.DeleteModel, service_pb2.DeleteModelRequest(name=name))

    def _pages(self, method, request, items):
        """Every item of a paged list: the pages' `items` fields, following next_page_token."""
        while True:
            page = self._call(method, request)
            yield from getattr(page, items)
            if not page.next_page_token:
                return
            request.page_token = page.next_page_token

    def list_models(self, project, page_size=0):
        """Every model of the project, page by page."""
        return self._pages(self.models.ListModels, service_pb2.ListModelsRequest(
            project_id=project, page_size=page_size), "models")

    # ---- planning --------------------------------------------------------------------------

    def plan(self, model, options=None, request_id=None):
        """Queues a plan job, or returns the one this request made before; request_id defaults
        to one derived from model and options. A job the server ended without finishing it (a
        shutdown or a restart) is deleted and created again, under the same request_id."""
        options = options or plan_pb2.PlanOptions()
        request = service_pb2.CreatePlanJobRequest(
            model=model, options=options, request_id=request_id or request_id_for(model, options))
        job = self._call(self.planning.CreatePlanJob, request)
        interrupted = (job.cancel_reason == service_pb2.Job.SERVER_SHUTDOWN or
                       (job.state == service_pb2.Job.FAILED and
                        job.error_code == _ABORTED))
        if interrupted:
            self.delete_job(job.name)
            job = self._call(self.planning.CreatePlanJob, request)
        return job

    def cancel_job(self, name):
        return self._call(self.planning.CancelJob, service_pb2.CancelJobRequest(name=name))

    def delete_job(self, name):
        """Removes a finished job with its plan and files (its request_id is free again)."""
        self._call(self.planning.DeleteJob, service_pb2.DeleteJobRequest(name=name))

    def list_jobs(self, project, state=0, page_size=0):
        """Every job of the project (of one Job.State when given), page by page."""
        return self._pages(self.planning.ListJobs, service_pb2.ListJobsRequest(
            project_id=project, state=state, page_size=page_size), "jobs")

    def get_job(self, name):
        return self._call(self.planning.GetJob, service_pb2.GetJobRequest(name=name))

    def watch(self, name, timeout_s=3600.0):
        """Yields the job's states (WatchJob) until it ends."""
        try:
            for job in self.planning.WatchJob(service_pb2.WatchJobRequest(name=name),
                                              timeout=timeout_s, metadata=self.metadata):
                yield job
        except grpc.RpcError as e:
            raise CovplanError(e) from None

    def get_plan(self, job):
        return self._call(self.planning.GetPlan, service_pb2.GetPlanRequest(job=job))

    def get_plan_files(self, job):
        """{file name: bytes} of the plan's files (plan.json, route.ply, maps, plan.glb, ...)."""
        files = self._call(self.planning.GetPlanFiles, service_pb2.GetPlanRequest(job=job), 120)
        return {f.name: f.data for f in files.files}

    def health(self, service=""):
        """grpc.health.v1's status name for the whole server ("") or a service by name
        ("covplan.v1.PlanningService"): "SERVING" or "NOT_SERVING"."""
        check = self.channel.unary_unary(
            "/grpc.health.v1.Health/Check",
            request_serializer=health_pb2.HealthCheckRequest.SerializeToString,
            response_deserializer=health_pb2.HealthCheckResponse.FromString)
        try:
            answer = check(health_pb2.HealthCheckRequest(service=service), timeout=self.timeout_s)
        except grpc.RpcError as e:
            raise CovplanError(e) from None
        return health_pb2.HealthCheckResponse.ServingStatus.Name(answer.status)

    def robot_profiles(self):
        return list(self._call(self.profiles.ListRobotProfiles,
                               service_pb2.ListRobotProfilesRequest()).profiles)

    def sensor_profiles(self):
        return list(self._call(self.profiles.ListSensorProfiles,
                               service_pb2.ListSensorProfilesRequest()).profiles)
