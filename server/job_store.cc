#include "server/job_store.h"

#include "server/store/postgres_job_store.h"
#include "server/store/sqlite_job_store.h"

namespace covplan::server {

// Version 1: models, jobs, plans, plan files, sessions, tokens; 2: indexes for shared uploads,
// request ids and a job's sessions. Each backend's migration list ends here (checked at open).
int JobStore::LatestSchemaVersion() { return 2; }

bool JobStore::IsPostgres(const std::string& location) {
  return location.rfind("postgres://", 0) == 0 || location.rfind("postgresql://", 0) == 0;
}

absl::StatusOr<std::unique_ptr<JobStore>> JobStore::Open(const std::string& location) {
  if (IsPostgres(location)) return OpenPostgresJobStore(location);
  return OpenSqliteJobStore(location);
}

}  // namespace covplan::server
