// Serving: covplan-server's gRPC services (ModelService, PlanningService, ExecutionService,
// grpc.health.v1, reflection) and metrics over a data directory, until SIGTERM or SIGINT. Then
// health goes NOT_SERVING, new work is refused, running jobs are cancelled, calls in flight get
// up to 5 s, and Serve returns 0. It returns 1 when it cannot listen.
#ifndef COVPLAN_SERVER_SERVE_H_
#define COVPLAN_SERVER_SERVE_H_

#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "server/job_store.h"
#include "server/server_config.h"

namespace covplan::server {

// Creates the data directory and checks that it can be written: FailedPrecondition, in words a
// person reads, when it cannot. A folder with a job store that only a full disk stops writing
// is served (reads work) with a warning.
absl::Status PrepareDataDir(const std::string& data_dir);

int Serve(ServerConfig config, JobStore* store,
          std::shared_ptr<grpc::ServerCredentials> credentials);

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_SERVE_H_
