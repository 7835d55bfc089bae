// JobStore: the service's durable state behind one interface, with two backends:
//   - SQLite (server/store/sqlite_job_store.cc), the embedded default: one file in the data
//     directory with a rollback journal;
//   - PostgreSQL (server/store/postgres_job_store.cc), for replicas that share one store:
//     selected by a location "postgres://..." or "postgresql://..." (a libpq connection URI).
// Models, jobs, plans, plan files, execution sessions and access tokens are stored as serialised
// protobuf messages with the columns queries need. Every write is a transaction, so after a crash
// (also kill -9) the store holds every finished job and plan. Both backends version their schema
// the same way (LatestSchemaVersion) and bring a store up to it when opened.
//
// Lists are ordered by bytes (names compared as byte strings on both backends).
//
// Thread safety: all methods may be called from any thread (each backend serialises its calls
// on one connection).
#ifndef COVPLAN_SERVER_JOB_STORE_H_
#define COVPLAN_SERVER_JOB_STORE_H_

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "covplan/v1/execution.pb.h"
#include "covplan/v1/service.pb.h"

namespace covplan::server {

// The wall clock in Unix milliseconds: the store's and the managers' timestamps.
inline int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// SUCCEEDED, FAILED or CANCELLED: a job in one of these never changes again.
inline bool Terminal(v1::Job::State s) {
  return s == v1::Job::SUCCEEDED || s == v1::Job::FAILED || s == v1::Job::CANCELLED;
}

// A project's access token as stored: never the secret itself, only its sha256.
struct TokenRecord {
  std::string id, project, secret_sha256, label;
  int64_t created_unix_ms = 0;
  bool revoked = false;
};

// The message a claim stores (JobStore::ClaimJob): RUNNING for `owner` from `now_ms`, the
// attempt counted, the progress of an attempt before cleared. Both backends use it.
v1::Job ClaimedJob(v1::Job job, const std::string& owner, int64_t now_ms);
// The lease of a claim: "<owner>#<attempt>" (the claimed job's attempt), unique per job.
std::string LeaseOf(const v1::Job& claimed);

class JobStore {
 public:
  // Opens (or creates) the store at `location` and brings its schema to LatestSchemaVersion(),
  // each step in a transaction: a "postgres://" or "postgresql://" URI selects PostgreSQL,
  // anything else is a SQLite file's path. FAILED_PRECONDITION for a store of a newer schema than
  // this build knows; UNAVAILABLE when it cannot be reached or written.
  static absl::StatusOr<std::unique_ptr<JobStore>> Open(const std::string& location);
  // Whether `location` names a PostgreSQL store.
  static bool IsPostgres(const std::string& location);
  virtual ~JobStore() = default;
  static int LatestSchemaVersion();
  virtual int schema_version() = 0;  // the store's own, -1 when it cannot be read
  // "sqlite" or "postgres", and where (a PostgreSQL location without its password).
  virtual std::string backend() const = 0;
  virtual std::string description() const = 0;

  // Who converts a model: the replica holding it until until_ms (renewed while it converts;
  // empty and 0 alone on a store).
  struct ConversionLease {
    std::string owner;
    int64_t until_ms = 0;
  };
  virtual absl::Status PutModel(const v1::Model& model, const std::string& upload_path,
                                const std::string& params_json, const ConversionLease& lease) = 0;
  absl::Status PutModel(const v1::Model& model, const std::string& upload_path,
                        const std::string& params_json) {
    return PutModel(model, upload_path, params_json, {});
  }
  // Updates a model that is still stored (NotFound once it was deleted: a conversion that
  // ends after DeleteModel must not bring it back).
  virtual absl::Status UpdateModel(const v1::Model& model) = 0;
  virtual absl::StatusOr<v1::Model> GetModel(const std::string& name) = 0;
  // The model's stored upload and its conversion parameters (JSON).
  virtual absl::StatusOr<std::pair<std::string, std::string>> ModelFiles(
      const std::string& name) = 0;
  virtual std::vector<v1::Model> ListModels(const std::string& project) = 0;  // by name
  virtual absl::Status DeleteModel(const std::string& name) = 0;
  // How many models are converted from this stored upload (identical bytes are stored once).
  virtual int CountModelsWithUpload(const std::string& upload_path) = 0;

  virtual absl::Status PutJob(const v1::Job& job) = 0;  // insert or update
  virtual absl::StatusOr<v1::Job> GetJob(const std::string& name) = 0;
  // By create time, then name; all projects when `project` is empty, all states when UNSPECIFIED.
  virtual std::vector<v1::Job> ListJobs(const std::string& project, v1::Job::State state) = 0;
  virtual std::map<v1::Job::State, uint64_t> CountJobsByState() = 0;
  // Removes the job, its plan, its files and its robot sessions in one transaction.
  virtual absl::Status DeleteJob(const std::string& name) = 0;
  virtual absl::StatusOr<v1::Job> FindJobByRequestId(const std::string& project,
                                                     const std::string& request_id) = 0;
  struct ActiveJobs {
    uint64_t queued = 0;  // all projects
    uint64_t project_queued_or_running = 0;
  };
  virtual absl::StatusOr<ActiveJobs> CountActiveJobs(const std::string& project) = 0;

  // Conversions (ModelManager): claims for `owner` until now_ms + lease_ms the PENDING and
  // CONVERTING models whose lease ended before now_ms (their replica died, or stopped and gave
  // them up); their names.
  virtual absl::StatusOr<std::vector<std::string>> ClaimConversions(const std::string& owner,
                                                                    int64_t now_ms,
                                                                    int64_t lease_ms) = 0;
  // Extends (or, with until_ms 0, gives up) `owner`'s leases on these models' conversions; the
  // ones it holds.
  virtual absl::StatusOr<std::set<std::string>> RenewConversions(
      const std::string& owner, const std::vector<std::string>& models, int64_t until_ms) = 0;

  // --- Work distribution: replicas sharing the store run its queued jobs (JobManager) ---
  // A job a replica holds is RUNNING under a lease until the lease ends; the replica renews it
  // while it runs the job. Each claim has a lease of its own ("<owner>#<attempt>", LeaseOf), and
  // every write of a held job is fenced by it: a run whose job was claimed again (by another
  // replica, or by its own after its renewals failed for longer than the lease) can no longer
  // change it.
  struct Claimed {
    v1::Job job;  // RUNNING, as stored by the claim
    std::string lease;
    bool cancel_requested = false;
  };
  // Claims the oldest QUEUED job, or else the oldest RUNNING one whose lease ended before
  // `now_ms` (its replica stopped renewing: it died), for `owner` until now_ms + lease_ms. The
  // stored message becomes RUNNING with attempt + 1, replica = owner, start time now, stage
  // "loading model" (and taken_over_from the last owner, for a takeover). NotFound when there
  // is no such job.
  virtual absl::StatusOr<Claimed> ClaimJob(const std::string& owner, int64_t now_ms,
                                           int64_t lease_ms) = 0;
  // Extends these leases (job name, lease: the ones a replica's runs hold) to `until_ms`; the
  // jobs still held by them, each with whether a cancel was asked for it. Only the leases named:
  // a replica started again under the same id (a pod's container restarted) must not keep its
  // dead run's jobs.
  using HeldJobs = std::vector<std::pair<std::string, std::string>>;
  virtual absl::StatusOr<std::map<std::string, bool>> RenewLeases(const HeldJobs& leases,
                                                                  int64_t until_ms) = 0;
  // Writes a job held by `lease`: its progress, or its end (then also its plan and files when
  // given, all in one transaction; the lease ends). FAILED_PRECONDITION when the lease no longer
  // holds it.
  virtual absl::Status PutHeldJob(const v1::Job& job, const std::string& lease,
                                  const v1::Plan* plan = nullptr,
                                  const v1::PlanFiles* files = nullptr) = 0;
  // Gives a held job back, as `job` (QUEUED), for any replica to claim (a replica stopping).
  virtual absl::Status ReleaseJob(const v1::Job& job, const std::string& lease) = 0;
  // Writes `job` (a CANCELLED one) over a job that is still QUEUED; FAILED_PRECONDITION when it
  // is not (claimed meanwhile).
  virtual absl::Status EndQueuedJob(const v1::Job& job) = 0;
  // Asks the replica running a job to cancel it (seen at its next lease renewal, or by the
  // replica that claims it next). NotFound for a job that is neither QUEUED nor RUNNING.
  virtual absl::Status RequestCancel(const std::string& name) = 0;

  virtual absl::Status PutPlan(const std::string& job, const v1::Plan& plan) = 0;
  virtual absl::StatusOr<v1::Plan> GetPlan(const std::string& job) = 0;
  virtual absl::Status PutPlanFiles(const std::string& job, const v1::PlanFiles& files) = 0;
  virtual absl::StatusOr<v1::PlanFiles> GetPlanFiles(const std::string& job) = 0;

  // Robot execution sessions, saved as they progress so a restarted server (or another replica)
  // resumes them. A state older than the stored one (a smaller last_sequence: a replica's copy
  // from before the robot moved on to another) is not written.
  virtual absl::Status PutSession(const v1::ExecutionSessionState& state) = 0;
  virtual absl::StatusOr<v1::ExecutionSessionState> GetSession(const std::string& id) = 0;

  // ALREADY_EXISTS for an id that is stored.
  virtual absl::Status PutToken(const TokenRecord& token) = 0;
  virtual absl::StatusOr<TokenRecord> GetToken(const std::string& id) = 0;
  // By create time, then id; all when `project` is empty.
  virtual std::vector<TokenRecord> ListTokens(const std::string& project) = 0;
  virtual absl::Status RevokeToken(const std::string& id) = 0;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_JOB_STORE_H_
