// RemoteClient: the covplan service from the client side (the BIM backend's view): upload a
// model, wait for it, create planning jobs, watch them, fetch plans. Every call has a deadline;
// errors come back as absl::Status with the server's code and message. One client per thread
// (a call after an UNAVAILABLE one replaces the channel).
#ifndef COVPLAN_CLIENT_REMOTE_REMOTE_CLIENT_H_
#define COVPLAN_CLIENT_REMOTE_REMOTE_CLIENT_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/remote/connection.h"
#include "covplan/v1/plan.pb.h"
#include "covplan/v1/service.pb.h"

namespace covplan::v1 {
class Model;
class Job;
}  // namespace covplan::v1

namespace covplan::remote {

class RemoteClient {
 public:
  // `token`: the project access token sent as `authorization: Bearer` metadata on every call;
  // empty: $COVPLAN_TOKEN, if set.
  explicit RemoteClient(const std::string& address, double deadline_s = 60,
                        const std::string& token = "");
  // The token and TLS as in connection.h (the environment fills empty fields).
  RemoteClient(const std::string& address, const ConnectionOptions& options,
               double deadline_s = 60);
  ~RemoteClient();
  // Not OK when the connection options could not be used (e.g. an unreadable TLS file); every
  // call then returns this status.
  absl::Status status() const;

  // Streams the file in 1 MiB chunks with its size and sha256.
  absl::StatusOr<v1::Model> Upload(const std::string& project, const std::string& path,
                                   const std::string& robot = "");
  // The same with the conversion fields of `conversion` (robot, transform, target selection,
  // IFC semantics); its project, file name, size and sha256 are filled in here.
  absl::StatusOr<v1::Model> Upload(const std::string& project, const std::string& path,
                                   const v1::UploadHeader& conversion);
  absl::StatusOr<v1::Model> GetModel(const std::string& name);
  // Polls until the model is READY or FAILED (FAILED is returned as a model, not an error).
  absl::StatusOr<v1::Model> WaitForModel(const std::string& name, double timeout_s);
  absl::StatusOr<std::vector<v1::Model>> ListModels(const std::string& project);
  absl::Status DeleteModel(const std::string& name);

  absl::StatusOr<v1::Job> CreatePlanJob(const std::string& model, const v1::PlanOptions& options,
                                        const std::string& request_id = "");
  absl::StatusOr<v1::Job> GetJob(const std::string& name);
  absl::StatusOr<v1::Job> CancelJob(const std::string& name);
  // A finished job, its plan and files (FAILED_PRECONDITION while it runs or a robot drives it).
  absl::Status DeleteJob(const std::string& name);
  absl::StatusOr<std::vector<v1::Job>> ListJobs(const std::string& project);
  // Streams the job's states to on_update until it ends; returns the final state.
  absl::StatusOr<v1::Job> Watch(const std::string& name,
                                const std::function<void(const v1::Job&)>& on_update,
                                double timeout_s);
  absl::StatusOr<v1::Plan> GetPlan(const std::string& job);
  // The files a local `covplan plan` writes, as (name, bytes).
  absl::StatusOr<std::vector<std::pair<std::string, std::string>>> GetPlanFiles(
      const std::string& job);
  absl::StatusOr<v1::Job> CreateSweep(const std::string& model, const v1::PlanOptions& base,
                                      const v1::SweepAxes& axes,
                                      const std::string& request_id = "");
  // grpc.health.v1: true when the server reports SERVING.
  // Whether the server's health check says SERVING, for the server as a whole or for one of its
  // health service names (a gRPC service, or "readiness": its job store answers).
  absl::StatusOr<bool> Serving(const std::string& service = "");

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace covplan::remote

#endif  // COVPLAN_CLIENT_REMOTE_REMOTE_CLIENT_H_
