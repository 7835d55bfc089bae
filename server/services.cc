#include "server/services.h"

#include <filesystem>
#include <fstream>

#include "absl/strings/str_format.h"
#include "core/util/sha256.h"
#include "core/util/utf8.h"
#include "server/resource_names.h"

namespace covplan::server {
namespace {

namespace fs = std::filesystem;

// Pages over an already ordered list: the token is the index to start at.
template <typename T, typename Add>
std::string Page(const std::vector<T>& all, int page_size, const std::string& token, Add add) {
  size_t start = 0;
  if (!token.empty()) start = std::strtoull(token.c_str(), nullptr, 10);
  const size_t size = page_size <= 0 ? 100 : std::min(page_size, 1000);
  for (size_t i = start; i < all.size() && i < start + size; ++i) add(all[i]);
  return start + size < all.size() ? std::to_string(start + size) : "";
}

}  // namespace

grpc::Status ToGrpc(const absl::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  // A message may echo a request's names; gRPC sends it as metadata, whose size is limited.
  constexpr size_t kMaxMessageBytes = 1024;
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()),
                      ToValidUtf8(std::string(s.message()), kMaxMessageBytes));
}

grpc::Status ModelServiceImpl::UploadModel(grpc::ServerContext* ctx,
                                           grpc::ServerReader<v1::UploadModelRequest>* in,
                                           v1::Model* out) {
  v1::UploadModelRequest msg;
  if (!in->Read(&msg) || !msg.has_header()) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "the first message must be the upload header"};
  }
  const v1::UploadHeader header = msg.header();
  if (!ValidProjectId(header.project_id())) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "header.project_id must be 1-63 letters, digits, '-' or '_'"};
  }
  if (auto denied = auth_->Check(*ctx, header.project_id()); !denied.ok()) return denied;
  if (header.size_bytes() > limits_.max_upload_bytes) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            absl::StrFormat("header.size_bytes %d exceeds the limit of %d bytes",
                            header.size_bytes(), limits_.max_upload_bytes)};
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
      return {grpc::StatusCode::RESOURCE_EXHAUSTED,
              absl::StrFormat("project %s has %d models and %d uploads arriving, its quota "
                              "(--max-models-per-project); delete one first",
                              header.project_id(), stored.size(), busy.count)};
    }
    if (limits_.max_project_bytes > 0 &&
        stored_bytes + busy.bytes + header.size_bytes() > limits_.max_project_bytes) {
      return {grpc::StatusCode::RESOURCE_EXHAUSTED,
              absl::StrFormat("project %s stores %d bytes of uploads and receives %d; %d more "
                              "would pass its quota of %d (--max-project-bytes); delete a model "
                              "first",
                              header.project_id(), stored_bytes, busy.bytes, header.size_bytes(),
                              limits_.max_project_bytes)};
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
  const std::string tmp = (fs::path(models_->upload_dir()) /
                           absl::StrFormat("receiving-%p-%d", static_cast<void*>(&msg), ::getpid()))
                              .string();
  uint64_t bytes = 0;
  Sha256 hash;
  {
    std::ofstream file(tmp, std::ios::binary);
    while (in->Read(&msg)) {
      if (!msg.has_chunk() && msg.part_case() != v1::UploadModelRequest::kChunk) {
        fs::remove(tmp);
        return {grpc::StatusCode::INVALID_ARGUMENT, "only the first message may be a header"};
      }
      bytes += msg.chunk().size();
      if (bytes > limits_.max_upload_bytes || bytes > header.size_bytes()) {
        fs::remove(tmp);
        return {grpc::StatusCode::INVALID_ARGUMENT,
                absl::StrFormat("received more than the %d bytes announced", header.size_bytes())};
      }
      hash.Update(msg.chunk());
      file.write(msg.chunk().data(), static_cast<std::streamsize>(msg.chunk().size()));
    }
    if (!file) {
      fs::remove(tmp);
      return {grpc::StatusCode::UNAVAILABLE, "cannot write the upload to disk"};
    }
  }
  if (bytes != header.size_bytes()) {
    fs::remove(tmp);
    return {grpc::StatusCode::INVALID_ARGUMENT,
            absl::StrFormat("upload stopped after %d of %d bytes; nothing was stored", bytes,
                            header.size_bytes())};
  }
  const std::string sha = hash.HexDigest();
  if (!header.sha256().empty() && header.sha256() != sha) {
    fs::remove(tmp);
    return {grpc::StatusCode::DATA_LOSS,
            "sha256 of the received bytes is " + sha + ", the header says " + header.sha256()};
  }
  auto model = models_->AcceptUpload(header, tmp, sha, bytes);
  if (!model.ok()) {
    fs::remove(tmp);
    return ToGrpc(model.status());
  }
  *out = *model;
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::GetModel(grpc::ServerContext* ctx, const v1::GetModelRequest* req,
                                        v1::Model* out) {
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  auto m = models_->Get(req->name());
  if (!m.ok()) return ToGrpc(m.status());
  *out = *m;
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::ListModels(grpc::ServerContext* ctx,
                                          const v1::ListModelsRequest* req,
                                          v1::ListModelsResponse* out) {
  if (!ValidProjectId(req->project_id())) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "project_id must be 1-63 letters, digits, '-' or '_'"};
  }
  if (auto denied = auth_->Check(*ctx, req->project_id()); !denied.ok()) return denied;
  const auto all = models_->List(req->project_id());
  out->set_next_page_token(Page(all, req->page_size(), req->page_token(),
                                [&](const v1::Model& m) { *out->add_models() = m; }));
  return grpc::Status::OK;
}

grpc::Status ModelServiceImpl::DeleteModel(grpc::ServerContext* ctx,
                                           const v1::DeleteModelRequest* req,
                                           v1::DeleteModelResponse*) {
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  return ToGrpc(models_->Delete(req->name()));
}

grpc::Status PlanningServiceImpl::CreatePlanJob(grpc::ServerContext* ctx,
                                                const v1::CreatePlanJobRequest* req, v1::Job* out) {
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->model())); !denied.ok()) return denied;
  auto job = jobs_->Create(*req);
  if (!job.ok()) return ToGrpc(job.status());
  *out = *job;
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::GetJob(grpc::ServerContext* ctx, const v1::GetJobRequest* req,
                                         v1::Job* out) {
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  auto job = jobs_->Get(req->name());
  if (!job.ok()) return ToGrpc(job.status());
  *out = *job;
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::ListJobs(grpc::ServerContext* ctx, const v1::ListJobsRequest* req,
                                           v1::ListJobsResponse* out) {
  if (!ValidProjectId(req->project_id())) {
    return {grpc::StatusCode::INVALID_ARGUMENT,
            "project_id must be 1-63 letters, digits, '-' or '_'"};
  }
  if (auto denied = auth_->Check(*ctx, req->project_id()); !denied.ok()) return denied;
  std::vector<v1::Job> all = store_->ListJobs(req->project_id(), req->state());
  for (auto& j : all) {  // the live state is newer than the stored one
    auto live = jobs_->Get(j.name());
    if (live.ok()) j = *live;
  }
  out->set_next_page_token(Page(all, req->page_size(), req->page_token(),
                                [&](const v1::Job& j) { *out->add_jobs() = j; }));
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::CancelJob(grpc::ServerContext* ctx,
                                            const v1::CancelJobRequest* req, v1::Job* out) {
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  auto job = jobs_->Cancel(req->name());
  if (!job.ok()) return ToGrpc(job.status());
  *out = *job;
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::WatchJob(grpc::ServerContext* ctx, const v1::WatchJobRequest* req,
                                           grpc::ServerWriter<v1::Job>* out) {
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->name())); !denied.ok()) return denied;
  // The current state first, then each new version until a terminal state.
  uint64_t version = 0, written = 0;
  for (;;) {
    auto job = jobs_->WaitForChange(req->name(), &version, std::chrono::milliseconds(500));
    if (!job.ok()) return ToGrpc(job.status());
    if (ctx->IsCancelled()) return {grpc::StatusCode::CANCELLED, "the client went away"};
    if (version != written) {
      if (!out->Write(*job)) return grpc::Status::OK;
      written = version;
      if (Terminal(job->state())) return grpc::Status::OK;
    }
    if (stopping_->load()) return {grpc::StatusCode::UNAVAILABLE, "the server is shutting down"};
  }
}

grpc::Status PlanningServiceImpl::GetPlanFiles(grpc::ServerContext* ctx,
                                               const v1::GetPlanRequest* req, v1::PlanFiles* out) {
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
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->model())); !denied.ok()) return denied;
  auto job = jobs_->CreateSweep(*req);
  if (!job.ok()) return ToGrpc(job.status());
  *out = *job;
  return grpc::Status::OK;
}

grpc::Status PlanningServiceImpl::GetPlan(grpc::ServerContext* ctx, const v1::GetPlanRequest* req,
                                          v1::Plan* out) {
  if (auto denied = auth_->Check(*ctx, ProjectOf(req->job())); !denied.ok()) return denied;
  auto job = jobs_->Get(req->job());
  if (!job.ok()) return ToGrpc(job.status());
  if (job->has_sweep_axes()) {
    return {grpc::StatusCode::FAILED_PRECONDITION,
            "job " + req->job() + " is a sweep: its result is the table in Job.sweep_result"};
  }
  if (job->state() != v1::Job::SUCCEEDED) {
    return {grpc::StatusCode::FAILED_PRECONDITION,
            "job " + req->job() + " is " + v1::Job::State_Name(job->state()) +
                (job->error().empty() ? "" : ": " + job->error()) +
                "; a plan exists once SUCCEEDED"};
  }
  auto plan = store_->GetPlan(req->job());
  if (!plan.ok()) return ToGrpc(plan.status());
  *out = *plan;
  return grpc::Status::OK;
}

grpc::Status ExecutionServiceImpl::Execute(
    grpc::ServerContext* ctx,
    grpc::ServerReaderWriter<v1::ExecutionEvent, v1::RobotUpdate>* stream) {
  v1::RobotUpdate update;
  if (!stream->Read(&update)) return grpc::Status::OK;
  // A new session names its job, a resumed one its id (projects/P/jobs/J/sessions/S).
  const std::string project =
      ProjectOf(update.session_id().empty() ? update.job() : update.session_id());
  if (auto denied = auth_->Check(*ctx, project); !denied.ok()) return denied;
  auto session = sessions_->Open(update);
  if (!session.ok()) return ToGrpc(session.status());
  do {
    if (ctx->IsCancelled()) return {grpc::StatusCode::CANCELLED, "the robot went away"};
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
