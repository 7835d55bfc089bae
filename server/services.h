// The gRPC services: thin adapters from the API (service.proto) to ModelManager and
// JobManager. The only translation unit of the server with generated gRPC headers besides
// main.cc.
#ifndef COVPLAN_SERVER_SERVICES_H_
#define COVPLAN_SERVER_SERVICES_H_

#include <atomic>
#include <map>
#include <memory>
#include <mutex>

#include "covplan/v1/service.grpc.pb.h"
#include "server/api_error.h"
#include "server/auth.h"
#include "server/execution_manager.h"
#include "server/job_manager.h"
#include "server/model_manager.h"

namespace covplan::server {

struct ServiceLimits {
  uint64_t max_upload_bytes = 512ull << 20;
  // A project's stored uploads, all models together, and how many models it keeps: an upload
  // past either is RESOURCE_EXHAUSTED before a byte is stored (0: no limit).
  uint64_t max_project_bytes = 20ull << 30;
  uint64_t max_models_per_project = 1000;
};

class ModelServiceImpl final : public v1::ModelService::Service {
 public:
  ModelServiceImpl(ModelManager* models, ServiceLimits limits, const Authorizer* auth)
      : models_(models), limits_(limits), auth_(auth) {}
  grpc::Status UploadModel(grpc::ServerContext* ctx, grpc::ServerReader<v1::UploadModelRequest>* in,
                           v1::Model* out) override;
  grpc::Status GetModel(grpc::ServerContext* ctx, const v1::GetModelRequest* req,
                        v1::Model* out) override;
  grpc::Status ListModels(grpc::ServerContext* ctx, const v1::ListModelsRequest* req,
                          v1::ListModelsResponse* out) override;
  grpc::Status DeleteModel(grpc::ServerContext* ctx, const v1::DeleteModelRequest* req,
                           v1::DeleteModelResponse* out) override;

 private:
  // Uploads being received count against their project's quotas from their header on, so two
  // uploads arriving at once cannot pass a quota together.
  struct Receiving {
    uint64_t bytes = 0;
    size_t count = 0;
  };
  ModelManager* models_;
  ServiceLimits limits_;
  const Authorizer* auth_;
  std::mutex receiving_mu_;
  std::map<std::string, Receiving> receiving_;  // by project
};

class PlanningServiceImpl final : public v1::PlanningService::Service {
 public:
  PlanningServiceImpl(JobManager* jobs, JobStore* store, ExecutionManager* sessions,
                      const std::atomic<bool>* stopping, const Authorizer* auth)
      : jobs_(jobs), store_(store), sessions_(sessions), stopping_(stopping), auth_(auth) {}
  grpc::Status CreatePlanJob(grpc::ServerContext* ctx, const v1::CreatePlanJobRequest* req,
                             v1::Job* out) override;
  grpc::Status GetJob(grpc::ServerContext* ctx, const v1::GetJobRequest* req,
                      v1::Job* out) override;
  grpc::Status ListJobs(grpc::ServerContext* ctx, const v1::ListJobsRequest* req,
                        v1::ListJobsResponse* out) override;
  grpc::Status CancelJob(grpc::ServerContext* ctx, const v1::CancelJobRequest* req,
                         v1::Job* out) override;
  grpc::Status WatchJob(grpc::ServerContext* ctx, const v1::WatchJobRequest* req,
                        grpc::ServerWriter<v1::Job>* out) override;
  grpc::Status GetPlan(grpc::ServerContext* ctx, const v1::GetPlanRequest* req,
                       v1::Plan* out) override;
  grpc::Status GetPlanFiles(grpc::ServerContext* ctx, const v1::GetPlanRequest* req,
                            v1::PlanFiles* out) override;
  grpc::Status CreateSweep(grpc::ServerContext* ctx, const v1::CreateSweepRequest* req,
                           v1::Job* out) override;
  grpc::Status DeleteJob(grpc::ServerContext* ctx, const v1::DeleteJobRequest* req,
                         v1::DeleteJobResponse* out) override;

 private:
  JobManager* jobs_;
  JobStore* store_;
  ExecutionManager* sessions_;
  const std::atomic<bool>* stopping_;
  const Authorizer* auth_;
};

// The server's profiles (core/model/profile_loader.h); no token needed.
class ProfileServiceImpl final : public v1::ProfileService::Service {
 public:
  grpc::Status ListRobotProfiles(grpc::ServerContext* ctx, const v1::ListRobotProfilesRequest* req,
                                 v1::ListRobotProfilesResponse* out) override;
  grpc::Status ListSensorProfiles(grpc::ServerContext* ctx,
                                  const v1::ListSensorProfilesRequest* req,
                                  v1::ListSensorProfilesResponse* out) override;
};

class ExecutionServiceImpl final : public v1::ExecutionService::Service {
 public:
  ExecutionServiceImpl(ExecutionManager* sessions, const Authorizer* auth)
      : sessions_(sessions), auth_(auth) {}
  grpc::Status Execute(
      grpc::ServerContext* ctx,
      grpc::ServerReaderWriter<v1::ExecutionEvent, v1::RobotUpdate>* stream) override;

 private:
  ExecutionManager* sessions_;
  const Authorizer* auth_;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_SERVICES_H_
