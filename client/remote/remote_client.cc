#include "client/remote/remote_client.h"

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "client/remote/error_details.h"
#include "core/util/sha256.h"
#include "covplan/v1/service.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace covplan::remote {
namespace {}  // namespace

struct RemoteClient::Impl {
  std::string address;
  ConnectionOptions options;   // resolved
  bool fresh_channel = false;  // the last call was UNAVAILABLE: the next gets a new channel
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::ModelService::Stub> models;
  std::unique_ptr<v1::PlanningService::Stub> planning;
  std::unique_ptr<grpc::health::v1::Health::Stub> health;
  double deadline_s;
  std::string authorization;  // "Bearer <token>" or empty
  absl::Status init;          // not OK: the TLS files could not be used; no call is made
  void Connect() {
    channel = MakeChannel(address, options, &init);  // not OK: every call says so
    models = v1::ModelService::NewStub(channel);
    planning = v1::PlanningService::NewStub(channel);
    health = grpc::health::v1::Health::NewStub(channel);
    fresh_channel = false;
  }
  // After UNAVAILABLE the next call reconnects on a new channel: a TLS channel of Debian's
  // gRPC 1.51 whose server went away keeps failing its handshakes long after the server is back
  // (grpc/grpc#33593), and a plaintext one waits out its reconnect backoff.
  absl::Status Result(const grpc::Status& s) {
    if (s.ok()) return absl::OkStatus();
    if (s.error_code() == grpc::StatusCode::UNAVAILABLE) fresh_channel = true;
    return FromGrpc(s);  // with the error's details (error_details.h)
  }
  // Before every call: a new channel if the last call was UNAVAILABLE, its deadline, the token.
  void Prepare(grpc::ClientContext& ctx, double seconds) {
    if (fresh_channel) Connect();
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)));
    if (!authorization.empty()) ctx.AddMetadata("authorization", authorization);
  }
};

RemoteClient::RemoteClient(const std::string& address, double deadline_s, const std::string& token)
    : RemoteClient(address, WithToken(token), deadline_s) {}

RemoteClient::RemoteClient(const std::string& address, const ConnectionOptions& options,
                           double deadline_s)
    : impl_(std::make_unique<Impl>()) {
  const ConnectionOptions resolved = WithEnvironment(options);
  if (!resolved.token.empty()) impl_->authorization = "Bearer " + resolved.token;
  impl_->deadline_s = deadline_s;
  impl_->address = address;
  impl_->options = resolved;
  impl_->Connect();
}

RemoteClient::~RemoteClient() = default;

absl::Status RemoteClient::status() const { return impl_->init; }

absl::StatusOr<v1::Model> RemoteClient::Upload(const std::string& project, const std::string& path,
                                               const std::string& robot) {
  v1::UploadHeader conversion;
  conversion.set_robot(robot);
  return Upload(project, path, conversion);
}

absl::StatusOr<v1::Model> RemoteClient::Upload(const std::string& project, const std::string& path,
                                               const v1::UploadHeader& conversion) {
  if (!impl_->init.ok()) return impl_->init;
  auto sha = Sha256File(path);
  if (!sha.ok()) return sha.status();
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) return absl::NotFoundError("cannot read " + path);
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, std::max(impl_->deadline_s, 10.0 + size / 1e6));
  v1::Model model;
  auto writer = impl_->models->UploadModel(&ctx, &model);
  v1::UploadModelRequest header;
  auto* h = header.mutable_header();
  *h = conversion;
  h->set_project_id(project);
  h->set_file_name(std::filesystem::path(path).filename().string());
  h->set_size_bytes(size);
  h->set_sha256(*sha);
  writer->Write(header);
  std::ifstream in(path, std::ios::binary);
  std::string buffer(1 << 20, '\0');
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    if (in.gcount() <= 0) break;
    v1::UploadModelRequest chunk;
    chunk.set_chunk(buffer.data(), static_cast<size_t>(in.gcount()));
    if (!writer->Write(chunk)) break;
  }
  writer->WritesDone();
  if (auto s = impl_->Result(writer->Finish()); !s.ok()) return s;
  return model;
}

absl::StatusOr<v1::Model> RemoteClient::GetModel(const std::string& name) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, impl_->deadline_s);
  v1::GetModelRequest req;
  req.set_name(name);
  v1::Model out;
  if (auto s = impl_->Result(impl_->models->GetModel(&ctx, req, &out)); !s.ok()) return s;
  return out;
}

absl::StatusOr<v1::Model> RemoteClient::WaitForModel(const std::string& name, double timeout_s) {
  if (!impl_->init.ok()) return impl_->init;
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  for (;;) {
    auto m = GetModel(name);
    if (!m.ok()) return m;
    if (m->state() == v1::Model::READY || m->state() == v1::Model::FAILED) return m;
    if (std::chrono::steady_clock::now() > end) {
      return absl::DeadlineExceededError("model " + name + " is still " +
                                         v1::Model::State_Name(m->state()));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

absl::StatusOr<std::vector<v1::Model>> RemoteClient::ListModels(const std::string& project) {
  if (!impl_->init.ok()) return impl_->init;
  std::vector<v1::Model> all;
  std::string token;
  do {
    grpc::ClientContext ctx;
    impl_->Prepare(ctx, impl_->deadline_s);
    v1::ListModelsRequest req;
    req.set_project_id(project);
    req.set_page_token(token);
    v1::ListModelsResponse out;
    if (auto s = impl_->Result(impl_->models->ListModels(&ctx, req, &out)); !s.ok()) return s;
    all.insert(all.end(), out.models().begin(), out.models().end());
    token = out.next_page_token();
  } while (!token.empty());
  return all;
}

absl::Status RemoteClient::DeleteModel(const std::string& name) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, impl_->deadline_s);
  v1::DeleteModelRequest req;
  req.set_name(name);
  v1::DeleteModelResponse out;
  return impl_->Result(impl_->models->DeleteModel(&ctx, req, &out));
}

absl::StatusOr<v1::Job> RemoteClient::CreatePlanJob(const std::string& model,
                                                    const v1::PlanOptions& options,
                                                    const std::string& request_id) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, impl_->deadline_s);
  v1::CreatePlanJobRequest req;
  req.set_model(model);
  *req.mutable_options() = options;
  req.set_request_id(request_id);
  v1::Job out;
  if (auto s = impl_->Result(impl_->planning->CreatePlanJob(&ctx, req, &out)); !s.ok()) return s;
  return out;
}

absl::StatusOr<v1::Job> RemoteClient::GetJob(const std::string& name) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, impl_->deadline_s);
  v1::GetJobRequest req;
  req.set_name(name);
  v1::Job out;
  if (auto s = impl_->Result(impl_->planning->GetJob(&ctx, req, &out)); !s.ok()) return s;
  return out;
}

absl::StatusOr<v1::Job> RemoteClient::CancelJob(const std::string& name) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, impl_->deadline_s);
  v1::CancelJobRequest req;
  req.set_name(name);
  v1::Job out;
  if (auto s = impl_->Result(impl_->planning->CancelJob(&ctx, req, &out)); !s.ok()) return s;
  return out;
}

absl::Status RemoteClient::DeleteJob(const std::string& name) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, impl_->deadline_s);
  v1::DeleteJobRequest req;
  req.set_name(name);
  v1::DeleteJobResponse out;
  return impl_->Result(impl_->planning->DeleteJob(&ctx, req, &out));
}

absl::StatusOr<std::vector<v1::Job>> RemoteClient::ListJobs(const std::string& project) {
  if (!impl_->init.ok()) return impl_->init;
  std::vector<v1::Job> all;
  std::string token;
  do {
    grpc::ClientContext ctx;
    impl_->Prepare(ctx, impl_->deadline_s);
    v1::ListJobsRequest req;
    req.set_project_id(project);
    req.set_page_token(token);
    v1::ListJobsResponse out;
    if (auto s = impl_->Result(impl_->planning->ListJobs(&ctx, req, &out)); !s.ok()) return s;
    all.insert(all.end(), out.jobs().begin(), out.jobs().end());
    token = out.next_page_token();
  } while (!token.empty());
  return all;
}

absl::StatusOr<v1::Job> RemoteClient::Watch(const std::string& name,
                                            const std::function<void(const v1::Job&)>& on_update,
                                            double timeout_s) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, timeout_s);
  v1::WatchJobRequest req;
  req.set_name(name);
  auto reader = impl_->planning->WatchJob(&ctx, req);
  v1::Job job, last;
  bool any = false;
  while (reader->Read(&job)) {
    any = true;
    last = job;
    if (on_update) on_update(job);
  }
  if (auto s = impl_->Result(reader->Finish()); !s.ok()) return s;
  if (!any) return absl::UnavailableError("the watch ended without a state");
  return last;
}

absl::StatusOr<v1::Plan> RemoteClient::GetPlan(const std::string& job) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, impl_->deadline_s);
  v1::GetPlanRequest req;
  req.set_job(job);
  v1::Plan out;
  if (auto s = impl_->Result(impl_->planning->GetPlan(&ctx, req, &out)); !s.ok()) return s;
  return out;
}

absl::StatusOr<std::vector<std::pair<std::string, std::string>>> RemoteClient::GetPlanFiles(
    const std::string& job) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, impl_->deadline_s);
  v1::GetPlanRequest req;
  req.set_job(job);
  v1::PlanFiles out;
  if (auto s = impl_->Result(impl_->planning->GetPlanFiles(&ctx, req, &out)); !s.ok()) return s;
  std::vector<std::pair<std::string, std::string>> files;
  for (auto& f : *out.mutable_files()) files.emplace_back(f.name(), std::move(*f.mutable_data()));
  return files;
}

absl::StatusOr<v1::Job> RemoteClient::CreateSweep(const std::string& model,
                                                  const v1::PlanOptions& base,
                                                  const v1::SweepAxes& axes,
                                                  const std::string& request_id) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, impl_->deadline_s);
  v1::CreateSweepRequest req;
  req.set_model(model);
  *req.mutable_base() = base;
  *req.mutable_axes() = axes;
  req.set_request_id(request_id);
  v1::Job out;
  if (auto s = impl_->Result(impl_->planning->CreateSweep(&ctx, req, &out)); !s.ok()) return s;
  return out;
}

absl::StatusOr<bool> RemoteClient::Serving(const std::string& service) {
  if (!impl_->init.ok()) return impl_->init;
  grpc::ClientContext ctx;
  impl_->Prepare(ctx, std::min(impl_->deadline_s, 5.0));
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service);
  grpc::health::v1::HealthCheckResponse out;
  if (auto s = impl_->Result(impl_->health->Check(&ctx, req, &out)); !s.ok()) return s;
  return out.status() == grpc::health::v1::HealthCheckResponse::SERVING;
}

}  // namespace covplan::remote
