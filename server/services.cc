#include "server/services.h"

#include <google/protobuf/util/time_util.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "absl/strings/ascii.h"
#include "absl/strings/str_format.h"
#include "core/model/profile_loader.h"
#include "core/util/file_io.h"
#include "core/util/sha256.h"
#include "server/api_error.h"
#include "server/page_token.h"
#include "server/resource_names.h"

namespace covplan::server {
namespace {

namespace fs = std::filesystem;

// One page of `all` after the request's token, in (create time, name) order; the next page's
// token ("" after the last page).
template <typename T, typename Add>
absl::StatusOr<std::string> Page(std::vector<T> all, int32_t page_size, const std::string& token,
                                 const PageScope& scope, Add add) {
  auto size = ResolvePageSize(page_size);
  if (!size.ok()) return size.status();
  auto after = DecodePageToken(token, scope);
  if (!after.ok()) return after.status();
  auto key = [](const T& t) { return std::make_pair(t.create_time_unix_ms(), t.name()); };
  std::stable_sort(all.begin(), all.end(), [&](const T& a, const T& b) { return key(a) < key(b); });
  auto it = all.begin();
  if (after->has_value()) {
    const auto last = std::make_pair((*after)->create_time_unix_ms, (*after)->name);
    it = std::upper_bound(all.begin(), all.end(), last,
                          [&](const auto& k, const T& t) { return k < key(t); });
  }
  int n = 0;
  for (; it != all.end() && n < *size; ++it, ++n) add(*it);
  if (it == all.end() || n == 0) return std::string();
  const T& last = *std::prev(it);
  return EncodePageToken(scope, PageCursor{last.create_time_unix_ms(), last.name()});
}

// The Unix-millisecond times of an answer also as Timestamps (left unset for 0: not yet).
template <typename Field>
void SetTimestamp(int64_t unix_ms, Field field) {
  if (unix_ms != 0) *field() = google::protobuf::util::TimeUtil::MillisecondsToTimestamp(unix_ms);
}

v1::Model WithTimestamps(v1::Model m) {
  SetTimestamp(m.create_time_unix_ms(), [&] { return m.mutable_create_time(); });
  SetTimestamp(m.update_time_unix_ms(), [&] { return m.mutable_update_time(); });
  return m;
}

v1::Job WithTimestamps(v1::Job j) {
  SetTimestamp(j.create_time_unix_ms(), [&] { return j.mutable_create_time(); });
  SetTimestamp(j.start_time_unix_ms(), [&] { return j.mutable_start_time(); });
  SetTimestamp(j.end_time_unix_ms(), [&] { return j.mutable_end_time(); });
  return j;
}

// A NOT_FOUND from a manager, with the reason of what was not found; other errors as they are.
absl::Status NotFoundAs(const absl::Status& s, std::string_view reason, const std::string& name) {
  if (s.code() != absl::StatusCode::kNotFound) return s;
  return WithReason(s, reason, {{"name", name}});
}

grpc::Status BadProjectId(std::string_view field) {
  return ApiError(grpc::StatusCode::INVALID_ARGUMENT,
                  std::string(field) + " must be 1-63 letters, digits, '-' or '_'",
                  "INVALID_PROJECT_ID", field);
}

}  // namespace

grpc::Status ModelServiceImpl::UploadModel(grpc::ServerContext* ctx,
                                           grpc::ServerReader<v1::UploadModelRequest>* in,
                                           v1::Model* out) {
  v1::UploadModelRequest msg;
  if (!in->Read(&msg) || !msg.has_header()) {
    return ApiError(grpc::StatusCode::INVALID_ARGUMENT,
                    "the first message must be the upload header", "HEADER_MISSING", "header");
  }
  const v1::UploadHeader header = msg.header();
  if (!ValidProjectId(header.project_id())) return BadProjectId("header.project_id");
  if (auto denied = auth_->Check(*ctx, header.project_id()); !denied.ok()) return denied;
  // Everything the header alone decides, before a byte is received.
  auto checked = models_->CheckHeader(header);
  if (!checked.ok()) return ToGrpc(checked.status());
  {  // a retry (header.request_id) whose header says enough is answered before its bytes
    auto retry = models_->FindRetry(header, header.sha256(), checked->params_json);
    if (!retry.ok()) return ToGrpc(retry.status());
    if (retry->has_value() && !header.sha256().empty()) {
      *out = WithTimestamps(**retry);
      return grpc::Status::OK;
    }
  }
  if (header.size_bytes() > limits_.max_upload_bytes) {
    return ApiError(grpc::StatusCode::RESOURCE_EXHAUSTED,
                    absl::StrFormat("header.size_bytes %d exceeds the limit of %d bytes",
                                    header.size_bytes(), limits_.max_upload_bytes),
                    "UPLOAD_TOO_LARGE", "header.size_bytes");
  }
  {  // the project's quotas, from what it stores and is receiving now (listed under the lock,
     // so an upload stored meanwhile is counted once, as stored or as arriving)
    std::lock_guard<std::mutex> lock(receiving_mu_);
    const auto stored = models_->List(header.project_id());
    uint64_t stored_bytes = 0;
    for (const auto& m : stored) stored_bytes += m.size_bytes();
    const auto it = receiving_.find(header.project_id());
    const Receiving busy = it == receiving_.end() ? Receiving{} : it->second;
    if (limits_.max_models_per_project > 0 &&
        stored.size() + busy.count >= limits_.max_models_per_project) {
      return ApiError(grpc::StatusCode::RESOURCE_EXHAUSTED,
                      absl::StrFormat("project %s has %d models and %d uploads arriving, its "
                                      "quota (--max-models-per-project); delete one first",
                                      header.project_id(), stored.size(), busy.count),
                      "PROJECT_MODEL_QUOTA_EXCEEDED");
    }
    if (limits_.max_project_bytes > 0 &&
        stored_bytes + busy.bytes + header.size_bytes() > limits_.max_project_bytes) {
      return ApiError(grpc::StatusCode::RESOURCE_EXHAUSTED,
                      absl::StrFormat("project %s stores %d bytes of uploads and receives %d; %d "
                                      "more would pass its quota of %d (--max-project-bytes); "
                                      "delete a model first",
                                      header.project_id(), stored_bytes, busy.bytes,
                                      header.size_bytes(), limits_.max_project_bytes),
                      "PROJECT_BYTES_QUOTA_EXCEEDED");
    }
    receiving_[header.project_id()].bytes += header.size_bytes();
    receiving_[header.project_id()].count += 1;
  }
  // Released when this call returns: by then the upload is stored (and listed) or dropped.
  struct Release {
    ModelServiceImpl* self;
    const v1::UploadHeader& header;
    ~Release() {
      std::lock_guard<std::mutex> lock(self->receiving_mu_);
      auto it = self->receiving_.find(header.project_id());
      if (it == self->receiving_.end()) return;
      it->second.bytes -= header.size_bytes();
      if (--it->second.count == 0) self->receiving_.erase(it);
    }
  } release{this, header};
  const std::string tmp =
      (fs::path(models_->upload_dir()) /
       absl::StrFormat("receiving-%p-%s", static_cast<void*>(&msg), ProcessTag()))
          .string();
  uint64_t bytes = 0;
  Sha256 hash;
  {
    std::ofstream file(tmp, std::ios::binary);
    while (in->Read(&msg)) {
      if (msg.has_header()) {  // (a message with neither part is an empty chunk)
        fs::remove(tmp);
        return ApiError(grpc::StatusCode::INVALID_ARGUMENT,
                        "only the first message may be a header", "HEADER_REPEATED", "header");
      }
      bytes += msg.chunk().size();
      if (bytes > limits_.max_upload_bytes || bytes > header.size_bytes()) {
        fs::remove(tmp);
        return ApiError(
            grpc::StatusCode::INVALID_ARGUMENT,
            absl::StrFormat("received more than the %d bytes announced", header.size_bytes()),
            "UPLOAD_LONGER_THAN_ANNOUNCED", "header.size_bytes");
      }
      hash.Update(msg.chunk());
      file.write(msg.chunk().data(), static_cast<std::streamsize>(msg.chunk().size()));
    }
    if (!file) {
      fs::remove(tmp);
      return ApiError(grpc::StatusCode::UNAVAILABLE, "cannot write the upload to disk",
                      "STORAGE_UNAVAILABLE");
    }
  }
  if (bytes != header.size_bytes()) {
    fs::remove(tmp);
    return ApiError(grpc::StatusCode::INVALID_ARGUMENT,
                    absl::StrFormat("upload stopped after %d of %d bytes; nothing was stored",
                                    bytes, header.size_bytes()),
                    "UPLOAD_INCOMPLETE", "header.size_bytes");
  }
  const std::string sha = hash.HexDigest();
  if (!header.sha256().empty() && absl::AsciiStrToLower(header.sha256()) != sha) {
    fs::remove(tmp);
    return ApiError(grpc::StatusCode::DATA_LOSS,
                    "sha256 of the received bytes is " + sha + ", the header says " +
                        header.sha256() + "; nothing was stored",
                    "CHECKSUM_MISMATCH", "header.sha256");
  }
  auto model = models_->AcceptUpload(header, tmp, sha, bytes);
  if (!model.ok()) {
    fs::remove(tmp);
    return ToGrpc(model.status());
  }
  *out = WithTimestamps(*model);
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::GetModel(grpc::ServerContext* ctx, const v1::GetModelRequest* req,
                                        v1::Model* out) {
  if (auto bad = CheckName(req->name(), {"models"}, "name"); !bad.ok()) return ToGrpc(bad);
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  auto m = models_->Get(req->name());
  if (!m.ok()) return ToGrpc(NotFoundAs(m.status(), "MODEL_NOT_FOUND", req->name()));
  *out = WithTimestamps(*m);
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::ListModels(grpc::ServerContext* ctx,
                                          const v1::ListModelsRequest* req,
                                          v1::ListModelsResponse* out) {
  if (!ValidProjectId(req->project_id())) return BadProjectId("project_id");
  if (auto denied = auth_->Check(*ctx, req->project_id()); !denied.ok()) return denied;
  auto next = Page(models_->List(req->project_id()), req->page_size(), req->page_token(),
                   PageScope{req->project_id(), "models"},
                   [&](const v1::Model& m) { *out->add_models() = WithTimestamps(m); });
  if (!next.ok()) return ToGrpc(next.status());
  out->set_next_page_token(*next);
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::DeleteModel(grpc::ServerContext* ctx,
                                           const v1::DeleteModelRequest* req,
                                           v1::DeleteModelResponse*) {
  if (auto bad = CheckName(req->name(), {"models"}, "name"); !bad.ok()) return ToGrpc(bad);
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  return ToGrpc(NotFoundAs(models_->Delete(req->name()), "MODEL_NOT_FOUND", req->name()));
}

grpc::Status PlanningServiceImpl::CreatePlanJob(grpc::ServerContext* ctx,
                                                const v1::CreatePlanJobRequest* req, v1::Job* out) {
  if (auto bad = CheckName(req->model(), {"models"}, "model"); !bad.ok()) return ToGrpc(bad);
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->model())); !denied.ok()) return denied;
  auto job = jobs_->Create(*req);
  if (!job.ok()) return ToGrpc(job.status());
  *out = WithTimestamps(*job);
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::GetJob(grpc::ServerContext* ctx, const v1::GetJobRequest* req,
                                         v1::Job* out) {
  if (auto bad = CheckName(req->name(), {"jobs"}, "name"); !bad.ok()) return ToGrpc(bad);
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  auto job = jobs_->Get(req->name());
  if (!job.ok()) return ToGrpc(NotFoundAs(job.status(), "JOB_NOT_FOUND", req->name()));
  *out = WithTimestamps(*job);
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::ListJobs(grpc::ServerContext* ctx, const v1::ListJobsRequest* req,
                                           v1::ListJobsResponse* out) {
  if (!ValidProjectId(req->project_id())) return BadProjectId("project_id");
  if (!v1::Job::State_IsValid(req->state())) {
    return ApiError(grpc::StatusCode::INVALID_ARGUMENT,
                    absl::StrFormat("state %d is not a Job.State", req->state()), "INVALID_FILTER",
                    "state");
  }
  if (auto denied = auth_->Check(*ctx, req->project_id()); !denied.ok()) return denied;
  std::vector<v1::Job> all = store_->ListJobs(req->project_id(), req->state());
  for (auto& j : all) {  // the live state is newer than the stored one
    auto live = jobs_->Get(j.name());
    if (live.ok()) j = *live;
  }
  const std::string filter = req->state() == v1::Job::STATE_UNSPECIFIED
                                 ? "jobs"
                                 : "jobs?state=" + v1::Job::State_Name(req->state());
  auto next = Page(std::move(all), req->page_size(), req->page_token(),
                   PageScope{req->project_id(), filter},
                   [&](const v1::Job& j) { *out->add_jobs() = WithTimestamps(j); });
  if (!next.ok()) return ToGrpc(next.status());
  out->set_next_page_token(*next);
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::CancelJob(grpc::ServerContext* ctx,
                                            const v1::CancelJobRequest* req, v1::Job* out) {
  if (auto bad = CheckName(req->name(), {"jobs"}, "name"); !bad.ok()) return ToGrpc(bad);
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  auto job = jobs_->Cancel(req->name());
  if (!job.ok()) return ToGrpc(NotFoundAs(job.status(), "JOB_NOT_FOUND", req->name()));
  *out = WithTimestamps(*job);
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::WatchJob(grpc::ServerContext* ctx, const v1::WatchJobRequest* req,
                                           grpc::ServerWriter<v1::Job>* out) {
  if (auto bad = CheckName(req->name(), {"jobs"}, "name"); !bad.ok()) return ToGrpc(bad);
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  // The current state first, then each new version until a terminal state.
  uint64_t version = 0, written = 0;
  for (;;) {
    auto job = jobs_->WaitForChange(req->name(), &version, std::chrono::milliseconds(500));
    if (!job.ok()) return ToGrpc(NotFoundAs(job.status(), "JOB_NOT_FOUND", req->name()));
    if (ctx->IsCancelled()) {
      return ApiError(grpc::StatusCode::CANCELLED, "the client went away", "CLIENT_CANCELLED");
    }
    if (version != written) {
      if (!out->Write(WithTimestamps(*job))) return grpc::Status::OK;
      written = version;
      if (Terminal(job->state())) return grpc::Status::OK;
    }
    if (stopping_->load()) {
      return ApiError(grpc::StatusCode::UNAVAILABLE,
                      "the server is shutting down; watch again on another replica or once it "
                      "is back",
                      "SHUTTING_DOWN");
    }
  }
}

grpc::Status PlanningServiceImpl::GetPlanFiles(grpc::ServerContext* ctx,
                                               const v1::GetPlanRequest* req, v1::PlanFiles* out) {
  if (auto bad = CheckName(req->job(), {"jobs"}, "job"); !bad.ok()) return ToGrpc(bad);
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->job())); !denied.ok()) return denied;
  v1::Plan unused;
  if (auto s = GetPlan(ctx, req, &unused); !s.ok()) return s;  // same states and errors
  auto files = store_->GetPlanFiles(req->job());
  if (!files.ok()) return ToGrpc(files.status());
  *out = *files;
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::CreateSweep(grpc::ServerContext* ctx,
                                              const v1::CreateSweepRequest* req, v1::Job* out) {
  if (auto bad = CheckName(req->model(), {"models"}, "model"); !bad.ok()) return ToGrpc(bad);
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->model())); !denied.ok()) return denied;
  auto job = jobs_->CreateSweep(*req);
  if (!job.ok()) return ToGrpc(job.status());
  *out = WithTimestamps(*job);
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::GetPlan(grpc::ServerContext* ctx, const v1::GetPlanRequest* req,
                                          v1::Plan* out) {
  if (auto bad = CheckName(req->job(), {"jobs"}, "job"); !bad.ok()) return ToGrpc(bad);
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->job())); !denied.ok()) return denied;
  auto job = jobs_->Get(req->job());
  if (!job.ok()) return ToGrpc(NotFoundAs(job.status(), "JOB_NOT_FOUND", req->job()));
  if (job->has_sweep_axes()) {
    return ApiError(grpc::StatusCode::FAILED_PRECONDITION,
                    "job " + req->job() +
                        " is a sweep: its result is the table in "
                        "Job.sweep_result",
                    "JOB_IS_SWEEP");
  }
  if (job->state() != v1::Job::SUCCEEDED) {
    return ToGrpc(WithReason(
        absl::FailedPreconditionError(
            "job " + req->job() + " is " + v1::Job::State_Name(job->state()) +
            (job->error().empty() ? "" : ": " + job->error()) + "; a plan exists once SUCCEEDED"),
        "JOB_NOT_SUCCEEDED", {{"state", v1::Job::State_Name(job->state())}}));
  }
  auto plan = store_->GetPlan(req->job());
  if (!plan.ok()) return ToGrpc(plan.status());
  *out = *plan;
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::DeleteJob(grpc::ServerContext* ctx,
                                            const v1::DeleteJobRequest* req,
                                            v1::DeleteJobResponse*) {
  if (auto bad = CheckName(req->name(), {"jobs"}, "name"); !bad.ok()) return ToGrpc(bad);
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  for (const auto& s : sessions_->LiveSessions(req->name())) {
    if (!s.done) {
      return ApiError(grpc::StatusCode::FAILED_PRECONDITION,
                      "robot " + s.robot + " drives the plan of job " + req->name() + " (session " +
                          s.id + "); delete the job once it is done",
                      "JOB_IN_USE");
    }
  }
  return ToGrpc(NotFoundAs(jobs_->Delete(req->name()), "JOB_NOT_FOUND", req->name()));
}

grpc::Status ProfileServiceImpl::ListRobotProfiles(grpc::ServerContext*,
                                                   const v1::ListRobotProfilesRequest*,
                                                   v1::ListRobotProfilesResponse* out) {
  for (auto& p : covplan::ListRobotProfiles()) *out->add_profiles() = std::move(p);
  return grpc::Status::OK;
}

grpc::Status ProfileServiceImpl::ListSensorProfiles(grpc::ServerContext*,
                                                    const v1::ListSensorProfilesRequest*,
                                                    v1::ListSensorProfilesResponse* out) {
  for (auto& p : covplan::ListSensorProfiles()) *out->add_profiles() = std::move(p);
  return grpc::Status::OK;
}

grpc::Status ExecutionServiceImpl::Execute(
    grpc::ServerContext* ctx,
    grpc::ServerReaderWriter<v1::ExecutionEvent, v1::RobotUpdate>* stream) {
  v1::RobotUpdate update;
  if (!stream->Read(&update)) return grpc::Status::OK;
  // A new session names its job, a resumed one its id (projects/P/jobs/J/sessions/S).
  const absl::Status bad = update.session_id().empty()
                               ? CheckName(update.job(), {"jobs"}, "job")
                               : CheckName(update.session_id(), {"jobs", "sessions"}, "session_id");
  if (!bad.ok()) return ToGrpc(bad);
  const std::string project =
      ProjectOf(update.session_id().empty() ? update.job() : update.session_id());
  if (auto denied = auth_->Check(*ctx, project); !denied.ok()) return denied;
  auto session = sessions_->Open(update);
  if (!session.ok()) return ToGrpc(session.status());
  do {
    if (ctx->IsCancelled()) {
      return ApiError(grpc::StatusCode::CANCELLED, "the robot went away", "CLIENT_CANCELLED");
    }
    auto events = sessions_->Handle(*session, update);
    if (!events.ok()) {
      // A malformed update is answered, not fatal: the session stays usable.
      v1::ExecutionEvent e;
      e.set_kind(v1::ExecutionEvent::PROGRESS);
      e.set_session_id(*session);
      e.set_ack_sequence(update.sequence());
      e.set_reason("update rejected: " + std::string(events.status().message()));
      if (!stream->Write(e)) return grpc::Status::OK;
      continue;
    }
    for (const auto& e : *events) {
      if (!stream->Write(e)) return grpc::Status::OK;  // reconnecting is the robot's move
    }
  } while (stream->Read(&update));
  return grpc::Status::OK;
}

}  // namespace covplan::server
