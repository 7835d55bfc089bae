#include "server/job_store.h"

#include "server/store/postgres_job_store.h"
#include "server/store/sqlite_job_store.h"

namespace covplan::server {

// Version 1: models, jobs, plans, plan files, sessions, tokens; 2: indexes for shared uploads,
// request ids and a job's sessions; 3: a job's owner, lease and cancel request, a session's last
// update (work distribution). Each backend's migration list ends here (checked at open).
int JobStore::LatestSchemaVersion() { return 3; }

v1::Job ClaimedJob(v1::Job j, const std::string& owner, int64_t now_ms) {
  if (j.state() == v1::Job::RUNNING) j.set_taken_over_from(j.replica());  // a takeover
  j.set_state(v1::Job::RUNNING);
  j.set_stage("loading model");
  j.set_start_time_unix_ms(now_ms);
  j.set_attempt(j.attempt() + 1);
  j.set_replica(owner);
  j.set_fraction_done(0);
  j.set_stage_fraction_done(0);
  j.set_remaining_s(0);
  j.set_stage_items_done(0);
  j.set_stage_items_total(0);
  j.clear_stage_items_unit();
  return j;
}

std::string LeaseOf(const v1::Job& claimed) {
  return claimed.replica() + "#" + std::to_string(claimed.attempt());
}

bool JobStore::IsPostgres(const std::string& location) {
  return location.rfind("postgres://", 0) == 0 || location.rfind("postgresql://", 0) == 0;
}

absl::StatusOr<std::unique_ptr<JobStore>> JobStore::Open(const std::string& location) {
  if (IsPostgres(location)) return OpenPostgresJobStore(location);
  return OpenSqliteJobStore(location);
}

}  // namespace covplan::server
