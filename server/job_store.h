// JobStore: the service's durable state in one SQLite file with a rollback journal
// (journal_mode=TRUNCATE, synchronous=FULL; not WAL: job_store.cc says why): models, jobs, plans
// and execution sessions as serialised protobuf messages with the columns queries need. Every
// write is a transaction, so after a crash (also kill -9) the file holds every finished job and
// plan.
//
// Thread safety: all methods may be called from any thread (one connection, one mutex).
#ifndef COVPLAN_SERVER_JOB_STORE_H_
#define COVPLAN_SERVER_JOB_STORE_H_

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "covplan/v1/execution.pb.h"
#include "covplan/v1/service.pb.h"

struct sqlite3;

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

class JobStore {
 public:
  // Opens (or creates) the file and brings its schema to LatestSchemaVersion(), each step in a
  // transaction; FAILED_PRECONDITION for a file of a newer schema than this build knows.
  static absl::StatusOr<std::unique_ptr<JobStore>> Open(const std::string& path);
  ~JobStore();
  static int LatestSchemaVersion();
  int schema_version();  // the file's (PRAGMA user_version)

  absl::Status PutModel(const v1::Model& model, const std::string& upload_path,
                        const std::string& params_json);
  // Updates a model that is still stored (NotFound once it was deleted: a conversion that
  // ends after DeleteModel must not bring it back).
  absl::Status UpdateModel(const v1::Model& model);
  absl::StatusOr<v1::Model> GetModel(const std::string& name);
  absl::StatusOr<std::pair<std::string, std::string>> ModelFiles(const std::string& name);
  std::vector<v1::Model> ListModels(const std::string& project);
  absl::Status DeleteModel(const std::string& name);
  // How many models are converted from this stored upload (identical bytes are stored once).
  int CountModelsWithUpload(const std::string& upload_path);

  absl::Status PutJob(const v1::Job& job);
  absl::StatusOr<v1::Job> GetJob(const std::string& name);
  std::vector<v1::Job> ListJobs(const std::string& project, v1::Job::State state);
  std::map<v1::Job::State, uint64_t> CountJobsByState();
  // Removes the job, its plan, its files and its robot sessions in one transaction.
  absl::Status DeleteJob(const std::string& name);
  absl::StatusOr<v1::Job> FindJobByRequestId(const std::string& project,
                                             const std::string& request_id);

  absl::Status PutPlan(const std::string& job, const v1::Plan& plan);
  absl::StatusOr<v1::Plan> GetPlan(const std::string& job);
  absl::Status PutPlanFiles(const std::string& job, const v1::PlanFiles& files);
  absl::StatusOr<v1::PlanFiles> GetPlanFiles(const std::string& job);

  // Robot execution sessions, saved as they progress so a restarted server resumes them.
  absl::Status PutSession(const v1::ExecutionSessionState& state);
  absl::StatusOr<v1::ExecutionSessionState> GetSession(const std::string& id);

  absl::Status PutToken(const TokenRecord& token);
  absl::StatusOr<TokenRecord> GetToken(const std::string& id);
  std::vector<TokenRecord> ListTokens(const std::string& project);  // all when empty
  absl::Status RevokeToken(const std::string& id);

 private:
  JobStore() = default;
  absl::Status Exec(const std::string& sql);
  absl::Status Migrate();
  sqlite3* db_ = nullptr;
  std::mutex mu_;
};

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_JOB_STORE_H_
