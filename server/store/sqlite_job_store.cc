#include "server/store/sqlite_job_store.h"

#include <sqlite3.h>

#include <cstdlib>
#include <mutex>
#include <vector>

#include "absl/strings/str_format.h"

namespace covplan::server {
namespace {

// A prepared statement that finalises itself.
class Statement {
 public:
  Statement(sqlite3* db, const char* sql) { sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr); }
  ~Statement() { sqlite3_finalize(stmt_); }
  bool ok() const { return stmt_ != nullptr; }
  Statement& Text(int i, const std::string& s) {
    sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Statement& Blob(int i, const std::string& s) {
    sqlite3_bind_blob(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Statement& Int(int i, int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  int Step() { return sqlite3_step(stmt_); }
  std::string Column(int i) {
    const void* p = sqlite3_column_blob(stmt_, i);
    return std::string(static_cast<const char*>(p), sqlite3_column_bytes(stmt_, i));
  }

 private:
  sqlite3_stmt* stmt_ = nullptr;
};

absl::Status Error(sqlite3* db, const std::string& what) {
  std::string message = what + ": " + sqlite3_errmsg(db);
  // The errors an operator can fix, said in their words.
  switch (sqlite3_errcode(db) & 0xff) {
    case SQLITE_IOERR:
    case SQLITE_READONLY:
    case SQLITE_CANTOPEN:
      message += " (the server's data directory cannot be written: read-only or failing disk?)";
      break;
    case SQLITE_FULL:
      message += " (the server's data directory is full)";
      break;
    default:
      break;
  }
  return absl::UnavailableError(message);
}

template <typename Message>
std::vector<Message> Rows(Statement& st) {
  std::vector<Message> out;
  while (st.Step() == SQLITE_ROW) {
    Message m;
    if (m.ParseFromString(st.Column(0))) out.push_back(std::move(m));
  }
  return out;
}

}  // namespace

// The SQLite backend: one connection, one mutex.
class SqliteJobStore final : public JobStore {
 public:
  ~SqliteJobStore() override { sqlite3_close(db_); }
  absl::Status Open(const std::string& path);

  int schema_version() override;
  std::string backend() const override { return "sqlite"; }
  std::string description() const override { return "SQLite file " + path_; }
  using JobStore::PutModel;
  absl::Status PutModel(const v1::Model& model, const std::string& upload_path,
                        const std::string& params_json, const ConversionLease& lease) override;
  absl::StatusOr<std::vector<std::string>> ClaimConversions(const std::string& owner,
                                                            int64_t now_ms,
                                                            int64_t lease_ms) override;
  absl::StatusOr<std::set<std::string>> RenewConversions(const std::string& owner,
                                                         const std::vector<std::string>& models,
                                                         int64_t until_ms) override;
  absl::Status UpdateModel(const v1::Model& model) override;
  absl::StatusOr<v1::Model> GetModel(const std::string& name) override;
  absl::StatusOr<std::pair<std::string, std::string>> ModelFiles(const std::string& name) override;
  std::vector<v1::Model> ListModels(const std::string& project) override;
  absl::Status DeleteModel(const std::string& name) override;
  int CountModelsWithUpload(const std::string& upload_path) override;
  absl::Status PutJob(const v1::Job& job) override;
  absl::StatusOr<v1::Job> GetJob(const std::string& name) override;
  std::vector<v1::Job> ListJobs(const std::string& project, v1::Job::State state) override;
  std::map<v1::Job::State, uint64_t> CountJobsByState() override;
  absl::Status DeleteJob(const std::string& name) override;
  absl::StatusOr<v1::Job> FindJobByRequestId(const std::string& project,
                                             const std::string& request_id) override;
  absl::StatusOr<ActiveJobs> CountActiveJobs(const std::string& project) override;
  absl::StatusOr<Claimed> ClaimJob(const std::string& owner, int64_t now_ms,
                                   int64_t lease_ms) override;
  absl::StatusOr<std::map<std::string, bool>> RenewLeases(const HeldJobs& leases,
                                                          int64_t until_ms) override;
  absl::Status PutHeldJob(const v1::Job& job, const std::string& lease, const v1::Plan* plan,
                          const v1::PlanFiles* files) override;
  absl::Status ReleaseJob(const v1::Job& job, const std::string& lease) override;
  absl::Status EndQueuedJob(const v1::Job& job) override;
  absl::Status RequestCancel(const std::string& name) override;
  absl::Status PutPlan(const std::string& job, const v1::Plan& plan) override;
  absl::StatusOr<v1::Plan> GetPlan(const std::string& job) override;
  absl::Status PutPlanFiles(const std::string& job, const v1::PlanFiles& files) override;
  absl::StatusOr<v1::PlanFiles> GetPlanFiles(const std::string& job) override;
  absl::Status PutSession(const v1::ExecutionSessionState& state) override;
  absl::StatusOr<v1::ExecutionSessionState> GetSession(const std::string& id) override;
  absl::Status PutToken(const TokenRecord& token) override;
  absl::StatusOr<TokenRecord> GetToken(const std::string& id) override;
  std::vector<TokenRecord> ListTokens(const std::string& project) override;
  absl::Status RevokeToken(const std::string& id) override;

 private:
  absl::Status Exec(const std::string& sql);
  absl::Status Migrate();
  // One statement of a transaction (mu_ held): its error, after a ROLLBACK.
  absl::Status StepOrRollback(Statement& st, const std::string& what);
  absl::Status PutPlanLocked(const char* table, const std::string& job, const std::string& bytes);
  std::string path_;
  sqlite3* db_ = nullptr;
  std::mutex mu_;
};

absl::StatusOr<std::unique_ptr<JobStore>> OpenSqliteJobStore(const std::string& path) {
  auto store = std::make_unique<SqliteJobStore>();
  if (auto st = store->Open(path); !st.ok()) return st;
  return store;
}

absl::Status SqliteJobStore::Open(const std::string& path) {
  path_ = path;
  if (sqlite3_open_v2(path.c_str(), &db_,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    return absl::UnavailableError("cannot open job store " + path + ": " +
                                  (db_ ? sqlite3_errmsg(db_) : "out of memory"));
  }
  sqlite3_busy_timeout(db_, 5000);
  for (const char* sql : {
           // A rollback journal, not WAL: WAL maps its index file (-shm) into memory, so a
           // disk that turns read-only would end the server with SIGBUS on the next read
           // (server_test's ReadOnlyDataDir* tests). One connection: WAL's concurrent
           // readers would buy nothing.
           "PRAGMA journal_mode=TRUNCATE",
           "PRAGMA synchronous=FULL",
       }) {
    if (auto st = Exec(sql); !st.ok()) return st;
  }
  return Migrate();
}

namespace {

// The schema's versions, oldest first; the file's PRAGMA user_version says how many it has.
// Append only: a released step never changes (a store at version k runs steps k+1.. at start).
struct Migration {
  const char* what;
  std::vector<const char*> sql;
};
const std::vector<Migration>& Migrations() {
  static const auto* steps = new std::vector<Migration>{
      {"models, jobs, plans, plan files, sessions, tokens",
       {// IF NOT EXISTS: stores from before versioning (user_version 0) have these already.
        "CREATE TABLE IF NOT EXISTS models (name TEXT PRIMARY KEY, project TEXT NOT NULL, "
        "message BLOB NOT NULL, upload_path TEXT NOT NULL, params_json TEXT NOT NULL)",
        "CREATE TABLE IF NOT EXISTS jobs (name TEXT PRIMARY KEY, project TEXT NOT NULL, "
        "state INTEGER NOT NULL, request_id TEXT NOT NULL, created INTEGER NOT NULL, "
        "message BLOB NOT NULL)",
        "CREATE INDEX IF NOT EXISTS jobs_by_project ON jobs (project, created)",
        "CREATE TABLE IF NOT EXISTS plans (job TEXT PRIMARY KEY, message BLOB NOT NULL)",
        "CREATE TABLE IF NOT EXISTS plan_files (job TEXT PRIMARY KEY, message BLOB NOT NULL)",
        "CREATE TABLE IF NOT EXISTS sessions (id TEXT PRIMARY KEY, job TEXT NOT NULL, "
        "message BLOB NOT NULL)",
        "CREATE TABLE IF NOT EXISTS tokens (id TEXT PRIMARY KEY, project TEXT NOT NULL, "
        "secret_sha256 TEXT NOT NULL, label TEXT NOT NULL, created INTEGER NOT NULL, "
        "revoked INTEGER NOT NULL DEFAULT 0)"}},
      {"indexes for shared uploads, request ids and a job's sessions",
       {"CREATE INDEX IF NOT EXISTS models_by_upload ON models (upload_path)",
        "CREATE INDEX IF NOT EXISTS jobs_by_request_id ON jobs (project, request_id)",
        "CREATE INDEX IF NOT EXISTS sessions_by_job ON sessions (job)"}},
      {"the owner, lease and cancel request of a job, the owner and lease of a conversion, a "
       "session's last update (work distribution)",
       {"ALTER TABLE jobs ADD COLUMN owner TEXT NOT NULL DEFAULT ''",
        "ALTER TABLE jobs ADD COLUMN lease_until INTEGER NOT NULL DEFAULT 0",
        "ALTER TABLE jobs ADD COLUMN cancel_requested INTEGER NOT NULL DEFAULT 0",
        "CREATE INDEX IF NOT EXISTS jobs_by_state ON jobs (state, created)",
        "ALTER TABLE sessions ADD COLUMN last_sequence INTEGER NOT NULL DEFAULT 0",
        "ALTER TABLE models ADD COLUMN state INTEGER NOT NULL DEFAULT 0",
        "ALTER TABLE models ADD COLUMN owner TEXT NOT NULL DEFAULT ''",
        "ALTER TABLE models ADD COLUMN lease_until INTEGER NOT NULL DEFAULT 0",
        "CREATE INDEX IF NOT EXISTS models_by_state ON models (state, lease_until)"}},
  };
  return *steps;
}

}  // namespace

int SqliteJobStore::schema_version() {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "PRAGMA user_version");
  return st.Step() == SQLITE_ROW ? std::atoi(st.Column(0).c_str()) : -1;
}

absl::Status SqliteJobStore::Migrate() {
  const int have = schema_version();
  const int latest = static_cast<int>(Migrations().size());
  if (latest != LatestSchemaVersion()) {
    return absl::InternalError(
        "the SQLite job store's migrations do not end at the schema version");
  }
  if (have < 0) return absl::UnavailableError("job store: cannot read its schema version");
  if (have > latest) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "the job store has schema version %d, written by a newer covplan-server; this one knows "
        "versions up to %d: run that version (or a newer one) on this data directory",
        have, latest));
  }
  for (int v = have; v < latest; ++v) {  // each step and its version number in one transaction
    if (auto st = Exec("BEGIN IMMEDIATE"); !st.ok()) return st;
    std::vector<std::string> sql(Migrations()[v].sql.begin(), Migrations()[v].sql.end());
    sql.push_back(absl::StrFormat("PRAGMA user_version = %d", v + 1));
    for (const auto& statement : sql) {
      if (auto st = Exec(statement); !st.ok()) {
        (void)Exec("ROLLBACK");
        return absl::UnavailableError(absl::StrFormat("job store: migration to version %d (%s): %s",
                                                      v + 1, Migrations()[v].what, st.message()));
      }
    }
    if (auto st = Exec("COMMIT"); !st.ok()) return st;
  }
  return absl::OkStatus();
}

absl::Status SqliteJobStore::Exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string message = err ? err : "unknown error";
    sqlite3_free(err);
    return absl::UnavailableError("job store: " + message);
  }
  return absl::OkStatus();
}

absl::Status SqliteJobStore::PutModel(const v1::Model& m, const std::string& upload_path,
                                      const std::string& params_json,
                                      const ConversionLease& lease) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "INSERT INTO models (name, project, message, upload_path, params_json, state, "
               "owner, lease_until) VALUES (?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT(name) DO UPDATE "
               "SET message = excluded.message, state = excluded.state");
  st.Text(1, m.name()).Text(2, m.project_id()).Blob(3, m.SerializeAsString());
  st.Text(4, upload_path).Text(5, params_json).Int(6, m.state()).Text(7, lease.owner);
  st.Int(8, lease.until_ms);
  return st.Step() == SQLITE_DONE ? absl::OkStatus() : Error(db_, "store model");
}

absl::StatusOr<std::vector<std::string>> SqliteJobStore::ClaimConversions(const std::string& owner,
                                                                          int64_t now_ms,
                                                                          int64_t lease_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "UPDATE models SET owner = ?, lease_until = ? WHERE state IN (1, 2) AND "
               "lease_until < ? RETURNING name");
  st.Text(1, owner).Int(2, now_ms + lease_ms).Int(3, now_ms);
  std::vector<std::string> claimed;
  int rc = 0;
  while ((rc = st.Step()) == SQLITE_ROW) claimed.push_back(st.Column(0));
  if (rc != SQLITE_DONE) return Error(db_, "claim conversions");
  return claimed;
}

absl::StatusOr<std::set<std::string>> SqliteJobStore::RenewConversions(
    const std::string& owner, const std::vector<std::string>& models, int64_t until_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  std::set<std::string> held;
  for (const auto& name : models) {
    Statement st(db_,
                 "UPDATE models SET lease_until = ? WHERE name = ? AND owner = ? AND state IN "
                 "(1, 2)");
    st.Int(1, until_ms).Text(2, name).Text(3, owner);
    if (st.Step() != SQLITE_DONE) return Error(db_, "renew conversions");
    if (sqlite3_changes(db_) > 0) held.insert(name);
  }
  return held;
}

absl::Status SqliteJobStore::UpdateModel(const v1::Model& m) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "UPDATE models SET message = ?, state = ? WHERE name = ?");
  st.Blob(1, m.SerializeAsString()).Int(2, m.state()).Text(3, m.name());
  if (st.Step() != SQLITE_DONE) return Error(db_, "update model");
  return sqlite3_changes(db_) > 0 ? absl::OkStatus() : absl::NotFoundError("no model " + m.name());
}

absl::StatusOr<v1::Model> SqliteJobStore::GetModel(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "SELECT message FROM models WHERE name = ?");
  st.Text(1, name);
  auto rows = Rows<v1::Model>(st);
  if (rows.empty()) return absl::NotFoundError("no model " + name);
  return rows.front();
}

absl::StatusOr<std::pair<std::string, std::string>> SqliteJobStore::ModelFiles(
    const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "SELECT upload_path, params_json FROM models WHERE name = ?");
  st.Text(1, name);
  if (st.Step() != SQLITE_ROW) return absl::NotFoundError("no model " + name);
  return std::make_pair(st.Column(0), st.Column(1));
}

std::vector<v1::Model> SqliteJobStore::ListModels(const std::string& project) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, project.empty() ? "SELECT message FROM models ORDER BY name"
                                    : "SELECT message FROM models WHERE project = ? ORDER BY name");
  if (!project.empty()) st.Text(1, project);
  return Rows<v1::Model>(st);
}

int SqliteJobStore::CountModelsWithUpload(const std::string& upload_path) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "SELECT COUNT(*) FROM models WHERE upload_path = ?");
  st.Text(1, upload_path);
  return st.Step() == SQLITE_ROW ? std::atoi(st.Column(0).c_str()) : 1;  // unknown: in use
}

absl::Status SqliteJobStore::DeleteModel(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "DELETE FROM models WHERE name = ?");
  st.Text(1, name);
  if (st.Step() != SQLITE_DONE) return Error(db_, "delete model");
  return sqlite3_changes(db_) > 0 ? absl::OkStatus() : absl::NotFoundError("no model " + name);
}

absl::Status SqliteJobStore::DeleteJob(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  if (auto s = Exec("BEGIN IMMEDIATE"); !s.ok()) return s;
  int deleted = 0;
  for (const char* sql :
       {"DELETE FROM jobs WHERE name = ?", "DELETE FROM plans WHERE job = ?",
        "DELETE FROM plan_files WHERE job = ?", "DELETE FROM sessions WHERE job = ?"}) {
    Statement st(db_, sql);
    st.Text(1, name);
    if (st.Step() != SQLITE_DONE) {
      const absl::Status error = Error(db_, "delete job");
      (void)Exec("ROLLBACK");
      return error;
    }
    if (deleted == 0) deleted = sqlite3_changes(db_);
  }
  if (deleted == 0) {
    (void)Exec("ROLLBACK");
    return absl::NotFoundError("no job " + name);
  }
  return Exec("COMMIT");
}

absl::Status SqliteJobStore::PutJob(const v1::Job& j) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "INSERT INTO jobs (name, project, state, request_id, created, message) VALUES "
               "(?, ?, ?, ?, ?, ?) ON CONFLICT(name) DO UPDATE SET state = excluded.state, "
               "message = excluded.message");
  st.Text(1, j.name()).Text(2, j.project_id()).Int(3, j.state()).Text(4, j.request_id());
  st.Int(5, j.create_time_unix_ms()).Blob(6, j.SerializeAsString());
  return st.Step() == SQLITE_DONE ? absl::OkStatus() : Error(db_, "store job");
}

absl::StatusOr<v1::Job> SqliteJobStore::GetJob(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "SELECT message FROM jobs WHERE name = ?");
  st.Text(1, name);
  auto rows = Rows<v1::Job>(st);
  if (rows.empty()) return absl::NotFoundError("no job " + name);
  return rows.front();
}

std::vector<v1::Job> SqliteJobStore::ListJobs(const std::string& project, v1::Job::State state) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "SELECT message FROM jobs WHERE (?1 = '' OR project = ?1) AND (?2 = 0 OR state = "
               "?2) ORDER BY created, name");
  st.Text(1, project).Int(2, state);
  return Rows<v1::Job>(st);
}

std::map<v1::Job::State, uint64_t> SqliteJobStore::CountJobsByState() {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "SELECT state, COUNT(*) FROM jobs GROUP BY state");
  std::map<v1::Job::State, uint64_t> counts;
  while (st.Step() == SQLITE_ROW) {
    counts[static_cast<v1::Job::State>(std::stoi(st.Column(0)))] = std::stoull(st.Column(1));
  }
  return counts;
}

absl::StatusOr<v1::Job> SqliteJobStore::FindJobByRequestId(const std::string& project,
                                                           const std::string& request_id) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "SELECT message FROM jobs WHERE project = ? AND request_id = ? LIMIT 1");
  st.Text(1, project).Text(2, request_id);
  auto rows = Rows<v1::Job>(st);
  if (rows.empty()) return absl::NotFoundError("no job with request id " + request_id);
  return rows.front();
}

absl::Status SqliteJobStore::PutPlan(const std::string& job, const v1::Plan& plan) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "INSERT OR REPLACE INTO plans (job, message) VALUES (?, ?)");
  st.Text(1, job).Blob(2, plan.SerializeAsString());
  return st.Step() == SQLITE_DONE ? absl::OkStatus() : Error(db_, "store plan");
}

absl::StatusOr<v1::Plan> SqliteJobStore::GetPlan(const std::string& job) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "SELECT message FROM plans WHERE job = ?");
  st.Text(1, job);
  auto rows = Rows<v1::Plan>(st);
  if (rows.empty()) return absl::NotFoundError("no plan for job " + job);
  return rows.front();
}

absl::Status SqliteJobStore::PutPlanFiles(const std::string& job, const v1::PlanFiles& files) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "INSERT OR REPLACE INTO plan_files (job, message) VALUES (?, ?)");
  st.Text(1, job).Blob(2, files.SerializeAsString());
  return st.Step() == SQLITE_DONE ? absl::OkStatus() : Error(db_, "store plan files");
}

absl::StatusOr<v1::PlanFiles> SqliteJobStore::GetPlanFiles(const std::string& job) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "SELECT message FROM plan_files WHERE job = ?");
  st.Text(1, job);
  auto rows = Rows<v1::PlanFiles>(st);
  if (rows.empty()) return absl::NotFoundError("no plan files for job " + job);
  return rows.front();
}

absl::Status SqliteJobStore::PutSession(const v1::ExecutionSessionState& state) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "INSERT INTO sessions (id, job, message, last_sequence) VALUES (?, ?, ?, ?) ON "
               "CONFLICT(id) DO UPDATE SET job = excluded.job, message = excluded.message, "
               "last_sequence = excluded.last_sequence WHERE sessions.last_sequence <= "
               "excluded.last_sequence");
  st.Text(1, state.session_id()).Text(2, state.job()).Blob(3, state.SerializeAsString());
  st.Int(4, static_cast<int64_t>(state.last_sequence()));
  return st.Step() == SQLITE_DONE ? absl::OkStatus() : Error(db_, "store execution session");
}

absl::StatusOr<v1::ExecutionSessionState> SqliteJobStore::GetSession(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "SELECT message FROM sessions WHERE id = ?");
  st.Text(1, id);
  auto rows = Rows<v1::ExecutionSessionState>(st);
  if (rows.empty()) return absl::NotFoundError("no execution session " + id);
  return rows.front();
}

absl::Status SqliteJobStore::PutToken(const TokenRecord& t) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "INSERT INTO tokens (id, project, secret_sha256, label, created, revoked) VALUES "
               "(?, ?, ?, ?, ?, ?)");
  st.Text(1, t.id).Text(2, t.project).Text(3, t.secret_sha256).Text(4, t.label);
  st.Int(5, t.created_unix_ms).Int(6, t.revoked ? 1 : 0);
  if (st.Step() == SQLITE_DONE) return absl::OkStatus();
  if ((sqlite3_errcode(db_) & 0xff) == SQLITE_CONSTRAINT) {
    return absl::AlreadyExistsError("token " + t.id + " exists");
  }
  return Error(db_, "store token");
}

namespace {
std::vector<TokenRecord> TokenRows(Statement& st) {
  std::vector<TokenRecord> out;
  while (st.Step() == SQLITE_ROW) {
    TokenRecord t;
    t.id = st.Column(0);
    t.project = st.Column(1);
    t.secret_sha256 = st.Column(2);
    t.label = st.Column(3);
    t.created_unix_ms = std::stoll(st.Column(4));
    t.revoked = st.Column(5) != "0";
    out.push_back(std::move(t));
  }
  return out;
}
}  // namespace

absl::StatusOr<TokenRecord> SqliteJobStore::GetToken(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(
      db_, "SELECT id, project, secret_sha256, label, created, revoked FROM tokens WHERE id = ?");
  st.Text(1, id);
  auto rows = TokenRows(st);
  if (rows.empty()) return absl::NotFoundError("no token " + id);
  return rows.front();
}

std::vector<TokenRecord> SqliteJobStore::ListTokens(const std::string& project) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "SELECT id, project, secret_sha256, label, created, revoked FROM tokens WHERE "
               "(?1 = '' OR project = ?1) ORDER BY created, id");
  st.Text(1, project);
  return TokenRows(st);
}

absl::Status SqliteJobStore::RevokeToken(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "UPDATE tokens SET revoked = 1 WHERE id = ?");
  st.Text(1, id);
  if (st.Step() != SQLITE_DONE) return Error(db_, "revoke token");
  return sqlite3_changes(db_) > 0 ? absl::OkStatus() : absl::NotFoundError("no token " + id);
}

absl::StatusOr<JobStore::ActiveJobs> SqliteJobStore::CountActiveJobs(const std::string& project) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "SELECT COALESCE(SUM(state = 1), 0), COALESCE(SUM(project = ? AND state IN (1, 2)), "
               "0) FROM jobs WHERE state IN (1, 2)");
  st.Text(1, project);
  if (st.Step() != SQLITE_ROW) return Error(db_, "count jobs");
  return ActiveJobs{std::stoull(st.Column(0)), std::stoull(st.Column(1))};
}

absl::Status SqliteJobStore::StepOrRollback(Statement& st, const std::string& what) {
  if (st.Step() == SQLITE_DONE) return absl::OkStatus();
  const absl::Status error = Error(db_, what);
  (void)Exec("ROLLBACK");
  return error;
}

absl::StatusOr<JobStore::Claimed> SqliteJobStore::ClaimJob(const std::string& owner, int64_t now_ms,
                                                           int64_t lease_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  if (auto s = Exec("BEGIN IMMEDIATE"); !s.ok()) return s;
  Claimed claimed;
  {
    Statement st(db_,
                 "SELECT message, cancel_requested FROM jobs WHERE state = 1 OR (state = 2 AND "
                 "lease_until < ?) ORDER BY state = 2, created, name LIMIT 1");
    st.Int(1, now_ms);
    if (st.Step() != SQLITE_ROW || !claimed.job.ParseFromString(st.Column(0))) {
      (void)Exec("ROLLBACK");
      return absl::NotFoundError("no job to claim");
    }
    claimed.cancel_requested = st.Column(1) != "0";
  }
  claimed.job = ClaimedJob(std::move(claimed.job), owner, now_ms);
  claimed.lease = LeaseOf(claimed.job);
  Statement up(db_,
               "UPDATE jobs SET state = 2, owner = ?, lease_until = ?, message = ? WHERE name = ?");
  up.Text(1, claimed.lease).Int(2, now_ms + lease_ms).Blob(3, claimed.job.SerializeAsString());
  up.Text(4, claimed.job.name());
  if (auto s = StepOrRollback(up, "claim job"); !s.ok()) return s;
  if (auto s = Exec("COMMIT"); !s.ok()) return s;
  return claimed;
}

absl::StatusOr<std::map<std::string, bool>> SqliteJobStore::RenewLeases(const HeldJobs& leases,
                                                                        int64_t until_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  std::map<std::string, bool> held;
  for (const auto& [name, lease] : leases) {
    Statement st(db_,
                 "UPDATE jobs SET lease_until = ? WHERE name = ? AND owner = ? AND state = 2 "
                 "RETURNING cancel_requested");
    st.Int(1, until_ms).Text(2, name).Text(3, lease);
    const int rc = st.Step();
    if (rc == SQLITE_ROW) {
      held[name] = st.Column(0) != "0";
    } else if (rc != SQLITE_DONE) {
      return Error(db_, "renew leases");
    }
  }
  return held;
}

absl::Status SqliteJobStore::PutPlanLocked(const char* table, const std::string& job,
                                           const std::string& bytes) {
  Statement st(
      db_,
      absl::StrFormat("INSERT OR REPLACE INTO %s (job, message) VALUES (?, ?)", table).c_str());
  st.Text(1, job).Blob(2, bytes);
  return StepOrRollback(st, absl::StrFormat("store %s", table));
}

absl::Status SqliteJobStore::PutHeldJob(const v1::Job& job, const std::string& lease,
                                        const v1::Plan* plan, const v1::PlanFiles* files) {
  std::lock_guard<std::mutex> lock(mu_);
  if (auto s = Exec("BEGIN IMMEDIATE"); !s.ok()) return s;
  Statement st(db_,
               "UPDATE jobs SET state = ?, message = ?, lease_until = CASE WHEN ? THEN 0 ELSE "
               "lease_until END WHERE name = ? AND owner = ? AND state = 2");
  st.Int(1, job.state()).Blob(2, job.SerializeAsString()).Int(3, Terminal(job.state()) ? 1 : 0);
  st.Text(4, job.name()).Text(5, lease);
  if (auto s = StepOrRollback(st, "store job"); !s.ok()) return s;
  if (sqlite3_changes(db_) == 0) {
    (void)Exec("ROLLBACK");
    return absl::FailedPreconditionError("job " + job.name() + " is no longer held by lease " +
                                         lease);
  }
  if (plan != nullptr) {
    if (auto s = PutPlanLocked("plans", job.name(), plan->SerializeAsString()); !s.ok()) return s;
  }
  if (files != nullptr) {
    if (auto s = PutPlanLocked("plan_files", job.name(), files->SerializeAsString()); !s.ok()) {
      return s;
    }
  }
  return Exec("COMMIT");
}

absl::Status SqliteJobStore::ReleaseJob(const v1::Job& job, const std::string& lease) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_,
               "UPDATE jobs SET state = 1, owner = '', lease_until = 0, message = ? WHERE name = ? "
               "AND owner = ? AND state = 2");
  st.Blob(1, job.SerializeAsString()).Text(2, job.name()).Text(3, lease);
  if (st.Step() != SQLITE_DONE) return Error(db_, "release job");
  return sqlite3_changes(db_) > 0
             ? absl::OkStatus()
             : absl::FailedPreconditionError("job " + job.name() + " is no longer held by lease " +
                                             lease);
}

absl::Status SqliteJobStore::EndQueuedJob(const v1::Job& job) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "UPDATE jobs SET state = ?, message = ? WHERE name = ? AND state = 1");
  st.Int(1, job.state()).Blob(2, job.SerializeAsString()).Text(3, job.name());
  if (st.Step() != SQLITE_DONE) return Error(db_, "end queued job");
  return sqlite3_changes(db_) > 0
             ? absl::OkStatus()
             : absl::FailedPreconditionError("job " + job.name() + " is no longer QUEUED");
}

absl::Status SqliteJobStore::RequestCancel(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  Statement st(db_, "UPDATE jobs SET cancel_requested = 1 WHERE name = ? AND state IN (1, 2)");
  st.Text(1, name);
  if (st.Step() != SQLITE_DONE) return Error(db_, "request cancel");
  return sqlite3_changes(db_) > 0 ? absl::OkStatus()
                                  : absl::NotFoundError("no queued or running job " + name);
}

}  // namespace covplan::server
