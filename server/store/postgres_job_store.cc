#include "server/store/postgres_job_store.h"

#include <libpq-fe.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace covplan::server {
namespace {

struct ResultDeleter {
  void operator()(PGresult* r) const { PQclear(r); }
};
using Result = std::unique_ptr<PGresult, ResultDeleter>;

// A statement's parameter: text, or raw bytes for a bytea column (sent in binary format).
struct Param {
  Param(std::string s) : value(std::move(s)) {}   // NOLINT: implicit on purpose
  Param(const char* s) : value(s) {}              // NOLINT
  Param(int64_t v) : value(std::to_string(v)) {}  // NOLINT
  static Param Bytes(std::string bytes) {
    Param p(std::move(bytes));
    p.binary = true;
    return p;
  }
  std::string value;
  bool binary = false;
};

// Results come in binary format: text and bytea columns are their bytes, integers big-endian.
std::string Bytes(const PGresult* r, int row, int column) {
  return std::string(PQgetvalue(r, row, column), PQgetlength(r, row, column));
}
int64_t Integer(const PGresult* r, int row, int column) {
  const auto* p = reinterpret_cast<const unsigned char*>(PQgetvalue(r, row, column));
  const int n = PQgetlength(r, row, column);
  uint64_t v = (n > 0 && n < 8 && (p[0] & 0x80)) ? ~uint64_t{0} : 0;  // sign of int2 and int4
  for (int i = 0; i < n; ++i) v = (v << 8) | p[i];
  return static_cast<int64_t>(v);
}
int64_t Changed(const PGresult* r) { return std::atoll(PQcmdTuples(const_cast<PGresult*>(r))); }

template <typename Message>
std::vector<Message> Rows(const PGresult* r) {
  std::vector<Message> out;
  for (int i = 0; i < PQntuples(r); ++i) {
    Message m;
    if (m.ParseFromString(Bytes(r, i, 0))) out.push_back(std::move(m));
  }
  return out;
}

// A text[] literal of `items`: each double-quoted, with \ and " escaped.
std::string TextArray(const std::vector<std::string>& items) {
  std::string array = "{";
  for (const auto& item : items) {
    if (array.size() > 1) array += ',';
    array += '"';
    for (char c : item) {
      if (c == '"' || c == '\\') array += '\\';
      array += c;
    }
    array += '"';
  }
  return array + '}';
}

std::vector<TokenRecord> TokenRows(const PGresult* r) {
  std::vector<TokenRecord> out;
  for (int i = 0; i < PQntuples(r); ++i) {
    TokenRecord t;
    t.id = Bytes(r, i, 0);
    t.project = Bytes(r, i, 1);
    t.secret_sha256 = Bytes(r, i, 2);
    t.label = Bytes(r, i, 3);
    t.created_unix_ms = Integer(r, i, 4);
    t.revoked = Integer(r, i, 5) != 0;
    out.push_back(std::move(t));
  }
  return out;
}

// The schema's versions, oldest first, as server/store/sqlite_job_store.cc has them (the same
// tables and indexes, in PostgreSQL's types). Append only.
struct Migration {
  const char* what;
  std::vector<const char*> sql;
};
const std::vector<Migration>& Migrations() {
  static const auto* steps = new std::vector<Migration>{
      {"models, jobs, plans, plan files, sessions, tokens",
       {"CREATE TABLE models (name TEXT PRIMARY KEY, project TEXT NOT NULL, message BYTEA NOT "
        "NULL, upload_path TEXT NOT NULL, params_json TEXT NOT NULL)",
        "CREATE TABLE jobs (name TEXT PRIMARY KEY, project TEXT NOT NULL, state INTEGER NOT NULL, "
        "request_id TEXT NOT NULL, created BIGINT NOT NULL, message BYTEA NOT NULL)",
        "CREATE INDEX jobs_by_project ON jobs (project, created)",
        "CREATE TABLE plans (job TEXT PRIMARY KEY, message BYTEA NOT NULL)",
        "CREATE TABLE plan_files (job TEXT PRIMARY KEY, message BYTEA NOT NULL)",
        "CREATE TABLE sessions (id TEXT PRIMARY KEY, job TEXT NOT NULL, message BYTEA NOT NULL)",
        "CREATE TABLE tokens (id TEXT PRIMARY KEY, project TEXT NOT NULL, secret_sha256 TEXT NOT "
        "NULL, label TEXT NOT NULL, created BIGINT NOT NULL, revoked INTEGER NOT NULL DEFAULT 0)"}},
      {"indexes for shared uploads, request ids and a job's sessions",
       {"CREATE INDEX models_by_upload ON models (upload_path)",
        "CREATE INDEX jobs_by_request_id ON jobs (project, request_id)",
        "CREATE INDEX sessions_by_job ON sessions (job)"}},
      {"the owner, lease and cancel request of a job, the owner and lease of a conversion, a "
       "session's last update (work distribution)",
       {"ALTER TABLE jobs ADD COLUMN owner TEXT NOT NULL DEFAULT ''",
        "ALTER TABLE jobs ADD COLUMN lease_until BIGINT NOT NULL DEFAULT 0",
        "ALTER TABLE jobs ADD COLUMN cancel_requested INTEGER NOT NULL DEFAULT 0",
        "CREATE INDEX jobs_by_state ON jobs (state, created)",
        "ALTER TABLE sessions ADD COLUMN last_sequence BIGINT NOT NULL DEFAULT 0",
        "ALTER TABLE models ADD COLUMN state INTEGER NOT NULL DEFAULT 0",
        "ALTER TABLE models ADD COLUMN owner TEXT NOT NULL DEFAULT ''",
        "ALTER TABLE models ADD COLUMN lease_until BIGINT NOT NULL DEFAULT 0",
        "CREATE INDEX models_by_state ON models (state, lease_until)",
        // Replicas create jobs at once: a retry on another replica must find the first job
        // (SQLite's one process serialises its creations itself, and older files may hold
        // duplicates an index would refuse).
        "CREATE UNIQUE INDEX jobs_unique_request_id ON jobs (project, request_id) WHERE "
        "request_id <> ''"}},
  };
  return *steps;
}

class PostgresJobStore final : public JobStore {
 public:
  ~PostgresJobStore() override { PQfinish(conn_); }
  absl::Status Open(const std::string& uri);

  int schema_version() override;
  std::string backend() const override { return "postgres"; }
  std::string description() const override { return description_; }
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
  // Runs one statement (mu_ held); UNAVAILABLE naming `what` when it fails, ALREADY_EXISTS for
  // a unique key that is taken. With kRetry, a statement that met a lost connection (the first
  // call after the database restarted) is sent once more on a new one: only for statements
  // that may run twice (reads, upserts), never inside a transaction.
  enum Retry { kNoRetry, kRetry };
  absl::StatusOr<Result> Run(const std::string& what, const char* sql,
                             const std::vector<Param>& params = {}, Retry retry = kNoRetry);
  absl::StatusOr<Result> RunOnce(const std::string& what, const char* sql,
                                 const std::vector<Param>& params);
  // Runs `statements` in one transaction; the first one's changed row count.
  absl::StatusOr<int64_t> Transaction(const std::string& what,
                                      const std::vector<const char*>& statements,
                                      const std::vector<Param>& params);
  absl::Status Migrate();
  // Runs a statement of an open transaction (mu_ held); on failure rolls it back.
  absl::StatusOr<Result> InTransaction(const std::string& what, const char* sql,
                                       const std::vector<Param>& params);
  template <typename Message>
  absl::StatusOr<Message> One(const std::string& what, const char* sql,
                              const std::vector<Param>& params, const std::string& missing);
  template <typename Message>
  std::vector<Message> All(const std::string& what, const char* sql,
                           const std::vector<Param>& params);
  // One statement that must change a row: `missing` (NOT_FOUND, or `code`) when none changed.
  absl::Status Updated(const std::string& what, const char* sql, const std::vector<Param>& params,
                       const std::string& missing, Retry retry,
                       absl::StatusCode code = absl::StatusCode::kNotFound);

  PGconn* conn_ = nullptr;
  std::string description_;
  std::mutex mu_;
};

absl::Status PostgresJobStore::Open(const std::string& uri) {
  description_ = DescribePostgresLocation(uri);
  // The URI's own settings win over these defaults (expand_dbname: later values override).
  const char* keys[] = {"connect_timeout", "fallback_application_name", "dbname", nullptr};
  const char* values[] = {"10", "covplan-server", uri.c_str(), nullptr};
  conn_ = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (conn_ == nullptr || PQstatus(conn_) != CONNECTION_OK) {
    std::string why = conn_ ? PQerrorMessage(conn_) : "out of memory";
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    return absl::UnavailableError(
        absl::StrCat("cannot connect to the job store (", description_, "): ", why));
  }
  // "relation already exists, skipping" and the like are not the log's business.
  PQsetNoticeProcessor(
      conn_, [](void*, const char*) {}, nullptr);
  return Migrate();
}

absl::StatusOr<Result> PostgresJobStore::Run(const std::string& what, const char* sql,
                                             const std::vector<Param>& params, Retry retry) {
  auto r = RunOnce(what, sql, params);
  if (r.ok() || retry == kNoRetry || PQstatus(conn_) == CONNECTION_OK) return r;
  return RunOnce(what, sql, params);  // the connection was lost: RunOnce opens it again
}

absl::StatusOr<Result> PostgresJobStore::RunOnce(const std::string& what, const char* sql,
                                                 const std::vector<Param>& params) {
  if (PQstatus(conn_) != CONNECTION_OK) PQreset(conn_);  // lost since the last call: reconnect
  if (PQstatus(conn_) != CONNECTION_OK) {
    std::string why = PQerrorMessage(conn_);
    while (!why.empty() && why.back() == '\n') why.pop_back();
    return absl::UnavailableError(
        absl::StrCat("job store: ", what, ": cannot reach ", description_, ": ", why));
  }
  std::vector<const char*> values;
  std::vector<int> lengths, formats;
  for (const Param& p : params) {
    values.push_back(p.value.c_str());
    lengths.push_back(static_cast<int>(p.value.size()));
    formats.push_back(p.binary ? 1 : 0);
  }
  Result r(PQexecParams(conn_, sql, static_cast<int>(params.size()), nullptr, values.data(),
                        lengths.data(), formats.data(), /*resultFormat=*/1));
  const ExecStatusType status = r ? PQresultStatus(r.get()) : PGRES_FATAL_ERROR;
  if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) return r;
  std::string why = r ? PQresultErrorMessage(r.get()) : PQerrorMessage(conn_);
  while (!why.empty() && why.back() == '\n') why.pop_back();
  const char* state = r ? PQresultErrorField(r.get(), PG_DIAG_SQLSTATE) : nullptr;
  if (state != nullptr && std::strcmp(state, "23505") == 0) {  // unique_violation
    return absl::AlreadyExistsError(absl::StrCat("job store: ", what, ": ", why));
  }
  std::string hint;
  if (state != nullptr && std::strncmp(state, "53", 2) == 0) {  // insufficient resources
    hint = " (the database server is out of disk, memory or connections)";
  } else if (PQstatus(conn_) != CONNECTION_OK) {
    hint = absl::StrCat(" (lost the connection to ", description_, ")");
  }
  return absl::UnavailableError(absl::StrCat("job store: ", what, ": ", why, hint));
}

absl::StatusOr<int64_t> PostgresJobStore::Transaction(const std::string& what,
                                                      const std::vector<const char*>& statements,
                                                      const std::vector<Param>& params) {
  if (auto begin = Run(what, "BEGIN"); !begin.ok()) return begin.status();
  int64_t first = -1;
  for (const char* sql : statements) {
    auto r = Run(what, sql, params);
    if (!r.ok()) {
      (void)Run(what, "ROLLBACK");
      return r.status();
    }
    if (first < 0) first = Changed(r->get());
  }
  if (auto commit = Run(what, "COMMIT"); !commit.ok()) return commit.status();
  return first;
}

template <typename Message>
absl::StatusOr<Message> PostgresJobStore::One(const std::string& what, const char* sql,
                                              const std::vector<Param>& params,
                                              const std::string& missing) {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run(what, sql, params, kRetry);
  if (!r.ok()) return r.status();
  auto rows = Rows<Message>(r->get());
  if (rows.empty()) return absl::NotFoundError(missing);
  return std::move(rows.front());
}

template <typename Message>
std::vector<Message> PostgresJobStore::All(const std::string& what, const char* sql,
                                           const std::vector<Param>& params) {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run(what, sql, params, kRetry);
  return r.ok() ? Rows<Message>(r->get()) : std::vector<Message>{};
}

absl::Status PostgresJobStore::Updated(const std::string& what, const char* sql,
                                       const std::vector<Param>& params, const std::string& missing,
                                       Retry retry, absl::StatusCode code) {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run(what, sql, params, retry);
  if (!r.ok()) return r.status();
  return Changed(r->get()) > 0 ? absl::OkStatus() : absl::Status(code, missing);
}

int PostgresJobStore::schema_version() {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run("read the schema version", "SELECT version FROM covplan_schema", {}, kRetry);
  if (!r.ok() || PQntuples(r->get()) != 1) return -1;
  return static_cast<int>(Integer(r->get(), 0, 0));
}

absl::Status PostgresJobStore::Migrate() {
  const int latest = static_cast<int>(Migrations().size());
  if (latest != LatestSchemaVersion()) {
    return absl::InternalError(
        "the PostgreSQL job store's migrations do not end at the schema "
        "version");
  }
  std::lock_guard<std::mutex> lock(mu_);
  // One step a transaction, each under an advisory lock: replicas that start together wait for
  // each other, and each reads the version the last one left.
  for (;;) {
    const std::string what = "schema migration";
    if (auto begin = Run(what, "BEGIN"); !begin.ok()) return begin.status();
    auto fail = [&](const absl::Status& status) {
      (void)Run(what, "ROLLBACK");
      return status;
    };
    for (const char* sql :
         {"SELECT pg_advisory_xact_lock(hashtext('covplan job store schema'))",
          "CREATE TABLE IF NOT EXISTS covplan_schema (version INTEGER NOT NULL)",
          "INSERT INTO covplan_schema SELECT 0 WHERE NOT EXISTS (SELECT 1 FROM covplan_schema)"}) {
      if (auto r = Run(what, sql); !r.ok()) return fail(r.status());
    }
    auto version = Run(what, "SELECT version FROM covplan_schema");
    if (!version.ok()) return fail(version.status());
    if (PQntuples(version->get()) != 1) {
      return fail(absl::FailedPreconditionError(
          "the job store's table covplan_schema has more than one row: not covplan's schema?"));
    }
    const int have = static_cast<int>(Integer(version->get(), 0, 0));
    if (have > latest) {
      return fail(absl::FailedPreconditionError(absl::StrFormat(
          "the job store has schema version %d, written by a newer covplan-server; this one "
          "knows versions up to %d: run that version (or a newer one) against this database",
          have, latest)));
    }
    if (have == latest) return Run(what, "COMMIT").status();
    for (const char* sql : Migrations()[have].sql) {
      if (auto r = Run(what, sql); !r.ok()) {
        return fail(absl::UnavailableError(
            absl::StrFormat("job store: migration to version %d (%s): %s", have + 1,
                            Migrations()[have].what, r.status().message())));
      }
    }
    if (auto r =
            Run(what, "UPDATE covplan_schema SET version = $1", {static_cast<int64_t>(have + 1)});
        !r.ok()) {
      return fail(r.status());
    }
    if (auto commit = Run(what, "COMMIT"); !commit.ok()) return commit.status();
  }
}

absl::Status PostgresJobStore::PutModel(const v1::Model& m, const std::string& upload_path,
                                        const std::string& params_json,
                                        const ConversionLease& lease) {
  std::lock_guard<std::mutex> lock(mu_);
  return Run("store model",
             "INSERT INTO models (name, project, message, upload_path, params_json, state, owner, "
             "lease_until) VALUES ($1, $2, $3, $4, $5, $6, $7, $8) ON CONFLICT (name) DO UPDATE "
             "SET message = excluded.message, state = excluded.state",
             {m.name(), m.project_id(), Param::Bytes(m.SerializeAsString()), upload_path,
              params_json, static_cast<int64_t>(m.state()), lease.owner, lease.until_ms},
             kRetry)
      .status();
}

absl::StatusOr<std::vector<std::string>> PostgresJobStore::ClaimConversions(
    const std::string& owner, int64_t now_ms, int64_t lease_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run("claim conversions",
               "UPDATE models SET owner = $1, lease_until = $2 WHERE name IN (SELECT name FROM "
               "models WHERE state IN (1, 2) AND lease_until < $3 FOR UPDATE SKIP LOCKED) "
               "RETURNING name",
               {owner, now_ms + lease_ms, now_ms});
  if (!r.ok()) return r.status();
  std::vector<std::string> claimed;
  for (int i = 0; i < PQntuples(r->get()); ++i) claimed.push_back(Bytes(r->get(), i, 0));
  return claimed;
}

absl::StatusOr<std::set<std::string>> PostgresJobStore::RenewConversions(
    const std::string& owner, const std::vector<std::string>& models, int64_t until_ms) {
  std::set<std::string> held;
  if (models.empty()) return held;
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run("renew conversions",
               "UPDATE models SET lease_until = $1 WHERE owner = $2 AND state IN (1, 2) AND name "
               "= ANY($3::text[]) RETURNING name",
               {until_ms, owner, TextArray(models)}, kRetry);
  if (!r.ok()) return r.status();
  for (int i = 0; i < PQntuples(r->get()); ++i) held.insert(Bytes(r->get(), i, 0));
  return held;
}

absl::Status PostgresJobStore::UpdateModel(const v1::Model& m) {
  return Updated("update model", "UPDATE models SET message = $1, state = $2 WHERE name = $3",
                 {Param::Bytes(m.SerializeAsString()), static_cast<int64_t>(m.state()), m.name()},
                 "no model " + m.name(), kRetry);
}

absl::StatusOr<v1::Model> PostgresJobStore::GetModel(const std::string& name) {
  return One<v1::Model>("read model", "SELECT message FROM models WHERE name = $1", {name},
                        "no model " + name);
}

absl::StatusOr<std::pair<std::string, std::string>> PostgresJobStore::ModelFiles(
    const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run("read model files", "SELECT upload_path, params_json FROM models WHERE name = $1",
               {name}, kRetry);
  if (!r.ok()) return r.status();
  if (PQntuples(r->get()) == 0) return absl::NotFoundError("no model " + name);
  return std::make_pair(Bytes(r->get(), 0, 0), Bytes(r->get(), 0, 1));
}

std::vector<v1::Model> PostgresJobStore::ListModels(const std::string& project) {
  return All<v1::Model>("list models",
                        "SELECT message FROM models WHERE ($1::text = '' OR project = $1::text) "
                        "ORDER BY name COLLATE \"C\"",
                        {project});
}

int PostgresJobStore::CountModelsWithUpload(const std::string& upload_path) {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run("count models", "SELECT COUNT(*) FROM models WHERE upload_path = $1", {upload_path},
               kRetry);
  if (!r.ok() || PQntuples(r->get()) != 1) return 1;  // unknown: in use
  return static_cast<int>(Integer(r->get(), 0, 0));
}

absl::Status PostgresJobStore::DeleteModel(const std::string& name) {
  return Updated("delete model", "DELETE FROM models WHERE name = $1", {name}, "no model " + name,
                 kNoRetry);  // run twice, it would say NotFound
}

absl::Status PostgresJobStore::DeleteJob(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  auto deleted =
      Transaction("delete job",
                  {"DELETE FROM jobs WHERE name = $1", "DELETE FROM plans WHERE job = $1",
                   "DELETE FROM plan_files WHERE job = $1", "DELETE FROM sessions WHERE job = $1"},
                  {name});
  if (!deleted.ok()) return deleted.status();
  return *deleted > 0 ? absl::OkStatus() : absl::NotFoundError("no job " + name);
}

absl::Status PostgresJobStore::PutJob(const v1::Job& j) {
  std::lock_guard<std::mutex> lock(mu_);
  return Run("store job",
             "INSERT INTO jobs (name, project, state, request_id, created, message) VALUES "
             "($1, $2, $3, $4, $5, $6) ON CONFLICT (name) DO UPDATE SET state = excluded.state, "
             "message = excluded.message",
             {j.name(), j.project_id(), static_cast<int64_t>(j.state()), j.request_id(),
              j.create_time_unix_ms(), Param::Bytes(j.SerializeAsString())},
             kRetry)
      .status();
}

absl::StatusOr<v1::Job> PostgresJobStore::GetJob(const std::string& name) {
  return One<v1::Job>("read job", "SELECT message FROM jobs WHERE name = $1", {name},
                      "no job " + name);
}

std::vector<v1::Job> PostgresJobStore::ListJobs(const std::string& project, v1::Job::State state) {
  return All<v1::Job>(
      "list jobs",
      "SELECT message FROM jobs WHERE ($1::text = '' OR project = $1::text) AND "
      "($2::integer = 0 OR state = $2::integer) ORDER BY created, name COLLATE \"C\"",
      {project, static_cast<int64_t>(state)});
}

std::map<v1::Job::State, uint64_t> PostgresJobStore::CountJobsByState() {
  std::lock_guard<std::mutex> lock(mu_);
  std::map<v1::Job::State, uint64_t> counts;
  auto r = Run("count jobs", "SELECT state, COUNT(*) FROM jobs GROUP BY state", {}, kRetry);
  if (!r.ok()) return counts;
  for (int i = 0; i < PQntuples(r->get()); ++i) {
    counts[static_cast<v1::Job::State>(Integer(r->get(), i, 0))] =
        static_cast<uint64_t>(Integer(r->get(), i, 1));
  }
  return counts;
}

absl::StatusOr<v1::Job> PostgresJobStore::FindJobByRequestId(const std::string& project,
                                                             const std::string& request_id) {
  return One<v1::Job>("find job",
                      "SELECT message FROM jobs WHERE project = $1 AND request_id = $2 LIMIT 1",
                      {project, request_id}, "no job with request id " + request_id);
}

absl::Status PostgresJobStore::PutPlan(const std::string& job, const v1::Plan& plan) {
  std::lock_guard<std::mutex> lock(mu_);
  return Run("store plan",
             "INSERT INTO plans (job, message) VALUES ($1, $2) ON CONFLICT (job) DO UPDATE SET "
             "message = excluded.message",
             {job, Param::Bytes(plan.SerializeAsString())}, kRetry)
      .status();
}

absl::StatusOr<v1::Plan> PostgresJobStore::GetPlan(const std::string& job) {
  return One<v1::Plan>("read plan", "SELECT message FROM plans WHERE job = $1", {job},
                       "no plan for job " + job);
}

absl::Status PostgresJobStore::PutPlanFiles(const std::string& job, const v1::PlanFiles& files) {
  std::lock_guard<std::mutex> lock(mu_);
  return Run("store plan files",
             "INSERT INTO plan_files (job, message) VALUES ($1, $2) ON CONFLICT (job) DO UPDATE "
             "SET message = excluded.message",
             {job, Param::Bytes(files.SerializeAsString())}, kRetry)
      .status();
}

absl::StatusOr<v1::PlanFiles> PostgresJobStore::GetPlanFiles(const std::string& job) {
  return One<v1::PlanFiles>("read plan files", "SELECT message FROM plan_files WHERE job = $1",
                            {job}, "no plan files for job " + job);
}

absl::Status PostgresJobStore::PutSession(const v1::ExecutionSessionState& state) {
  std::lock_guard<std::mutex> lock(mu_);
  return Run("store execution session",
             "INSERT INTO sessions (id, job, message, last_sequence) VALUES ($1, $2, $3, $4) ON "
             "CONFLICT (id) DO UPDATE SET job = excluded.job, message = excluded.message, "
             "last_sequence = excluded.last_sequence WHERE sessions.last_sequence <= "
             "excluded.last_sequence",
             {state.session_id(), state.job(), Param::Bytes(state.SerializeAsString()),
              static_cast<int64_t>(state.last_sequence())},
             kRetry)
      .status();
}

absl::StatusOr<v1::ExecutionSessionState> PostgresJobStore::GetSession(const std::string& id) {
  return One<v1::ExecutionSessionState>("read execution session",
                                        "SELECT message FROM sessions WHERE id = $1", {id},
                                        "no execution session " + id);
}

absl::Status PostgresJobStore::PutToken(const TokenRecord& t) {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run("store token",
               "INSERT INTO tokens (id, project, secret_sha256, label, created, revoked) VALUES "
               "($1, $2, $3, $4, $5, $6)",
               {t.id, t.project, t.secret_sha256, t.label, t.created_unix_ms,
                static_cast<int64_t>(t.revoked ? 1 : 0)});
  if (absl::IsAlreadyExists(r.status())) {
    return absl::AlreadyExistsError("token " + t.id + " exists");
  }
  return r.status();
}

absl::StatusOr<TokenRecord> PostgresJobStore::GetToken(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run("read token",
               "SELECT id, project, secret_sha256, label, created, revoked FROM tokens WHERE "
               "id = $1",
               {id}, kRetry);
  if (!r.ok()) return r.status();
  auto rows = TokenRows(r->get());
  if (rows.empty()) return absl::NotFoundError("no token " + id);
  return rows.front();
}

std::vector<TokenRecord> PostgresJobStore::ListTokens(const std::string& project) {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run("list tokens",
               "SELECT id, project, secret_sha256, label, created, revoked FROM tokens WHERE "
               "($1::text = '' OR project = $1::text) ORDER BY created, id COLLATE \"C\"",
               {project}, kRetry);
  return r.ok() ? TokenRows(r->get()) : std::vector<TokenRecord>{};
}

absl::Status PostgresJobStore::RevokeToken(const std::string& id) {
  return Updated("revoke token", "UPDATE tokens SET revoked = 1 WHERE id = $1", {id},
                 "no token " + id, kRetry);
}

absl::StatusOr<Result> PostgresJobStore::InTransaction(const std::string& what, const char* sql,
                                                       const std::vector<Param>& params) {
  auto r = Run(what, sql, params);
  if (!r.ok()) (void)Run(what, "ROLLBACK");
  return r;
}

absl::StatusOr<JobStore::ActiveJobs> PostgresJobStore::CountActiveJobs(const std::string& project) {
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run("count jobs",
               "SELECT COUNT(*) FILTER (WHERE state = 1), COUNT(*) FILTER (WHERE project = $1) "
               "FROM jobs WHERE state IN (1, 2)",
               {project}, kRetry);
  if (!r.ok()) return r.status();
  return ActiveJobs{static_cast<uint64_t>(Integer(r->get(), 0, 0)),
                    static_cast<uint64_t>(Integer(r->get(), 0, 1))};
}

absl::StatusOr<JobStore::Claimed> PostgresJobStore::ClaimJob(const std::string& owner,
                                                             int64_t now_ms, int64_t lease_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "claim job";
  if (auto begin = Run(what, "BEGIN"); !begin.ok()) return begin.status();
  // SKIP LOCKED: replicas claiming at once take different jobs, none waits for another.
  auto row = InTransaction(
      what,
      "SELECT message, cancel_requested FROM jobs WHERE state = 1 OR (state = 2 AND lease_until "
      "< $1) ORDER BY state = 2, created, name COLLATE \"C\" LIMIT 1 FOR UPDATE SKIP LOCKED",
      {now_ms});
  if (!row.ok()) return row.status();
  Claimed claimed;
  if (PQntuples(row->get()) == 0 || !claimed.job.ParseFromString(Bytes(row->get(), 0, 0))) {
    (void)Run(what, "ROLLBACK");
    return absl::NotFoundError("no job to claim");
  }
  claimed.cancel_requested = Integer(row->get(), 0, 1) != 0;
  claimed.job = ClaimedJob(std::move(claimed.job), owner, now_ms);
  claimed.lease = LeaseOf(claimed.job);
  if (auto up = InTransaction(what,
                              "UPDATE jobs SET state = 2, owner = $1, lease_until = $2, message = "
                              "$3 WHERE name = $4",
                              {claimed.lease, now_ms + lease_ms,
                               Param::Bytes(claimed.job.SerializeAsString()), claimed.job.name()});
      !up.ok()) {
    return up.status();
  }
  if (auto commit = Run(what, "COMMIT"); !commit.ok()) return commit.status();
  return claimed;
}

absl::StatusOr<std::map<std::string, bool>> PostgresJobStore::RenewLeases(const HeldJobs& leases,
                                                                          int64_t until_ms) {
  std::map<std::string, bool> held;
  if (leases.empty()) return held;
  std::vector<std::string> names, owners;
  for (const auto& [name, lease] : leases) {
    names.push_back(name);
    owners.push_back(lease);
  }
  std::lock_guard<std::mutex> lock(mu_);
  auto r = Run("renew leases",
               "UPDATE jobs SET lease_until = $1 WHERE state = 2 AND (name, owner) IN (SELECT * "
               "FROM unnest($2::text[], $3::text[])) RETURNING name, cancel_requested",
               {until_ms, TextArray(names), TextArray(owners)}, kRetry);
  if (!r.ok()) return r.status();
  for (int i = 0; i < PQntuples(r->get()); ++i) {
    held[Bytes(r->get(), i, 0)] = Integer(r->get(), i, 1) != 0;
  }
  return held;
}

namespace {
constexpr char kPutHeldJob[] =
    "UPDATE jobs SET state = $1, message = $2, lease_until = CASE WHEN $3::integer = 1 THEN 0 "
    "ELSE lease_until END WHERE name = $4 AND owner = $5 AND state = 2";
}  // namespace

absl::Status PostgresJobStore::PutHeldJob(const v1::Job& job, const std::string& lease,
                                          const v1::Plan* plan, const v1::PlanFiles* files) {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string what = "store job";
  const std::vector<Param> params = {
      static_cast<int64_t>(job.state()), Param::Bytes(job.SerializeAsString()),
      static_cast<int64_t>(Terminal(job.state()) ? 1 : 0), job.name(), lease};
  const absl::Status lost =
      absl::FailedPreconditionError("job " + job.name() + " is no longer held by lease " + lease);
  if (plan == nullptr && files == nullptr) {  // one statement: may be sent again
    auto r = Run(what, kPutHeldJob, params, kRetry);
    if (!r.ok()) return r.status();
    return Changed(r->get()) > 0 ? absl::OkStatus() : lost;
  }
  if (auto begin = Run(what, "BEGIN"); !begin.ok()) return begin.status();
  auto r = InTransaction(what, kPutHeldJob, params);
  if (!r.ok()) return r.status();
  if (Changed(r->get()) == 0) {
    (void)Run(what, "ROLLBACK");
    return lost;
  }
  if (plan != nullptr) {
    if (auto p = InTransaction("store plan",
                               "INSERT INTO plans (job, message) VALUES ($1, $2) ON CONFLICT "
                               "(job) DO UPDATE SET message = excluded.message",
                               {job.name(), Param::Bytes(plan->SerializeAsString())});
        !p.ok()) {
      return p.status();
    }
  }
  if (files != nullptr) {
    if (auto f = InTransaction("store plan files",
                               "INSERT INTO plan_files (job, message) VALUES ($1, $2) ON "
                               "CONFLICT (job) DO UPDATE SET message = excluded.message",
                               {job.name(), Param::Bytes(files->SerializeAsString())});
        !f.ok()) {
      return f.status();
    }
  }
  return Run(what, "COMMIT").status();
}

absl::Status PostgresJobStore::ReleaseJob(const v1::Job& job, const std::string& lease) {
  return Updated("release job",
                 "UPDATE jobs SET state = 1, owner = '', lease_until = 0, message = $1 WHERE name "
                 "= $2 AND owner = $3 AND state = 2",
                 {Param::Bytes(job.SerializeAsString()), job.name(), lease},
                 "job " + job.name() + " is no longer held by lease " + lease, kRetry,
                 absl::StatusCode::kFailedPrecondition);
}

absl::Status PostgresJobStore::EndQueuedJob(const v1::Job& job) {
  return Updated(
      "end queued job", "UPDATE jobs SET state = $1, message = $2 WHERE name = $3 AND state = 1",
      {static_cast<int64_t>(job.state()), Param::Bytes(job.SerializeAsString()), job.name()},
      "job " + job.name() + " is no longer QUEUED", kRetry, absl::StatusCode::kFailedPrecondition);
}

absl::Status PostgresJobStore::RequestCancel(const std::string& name) {
  return Updated("request cancel",
                 "UPDATE jobs SET cancel_requested = 1 WHERE name = $1 AND state IN (1, 2)", {name},
                 "no queued or running job " + name, kRetry);
}

}  // namespace

std::string DescribePostgresLocation(const std::string& uri) {
  char* error = nullptr;
  PQconninfoOption* options = PQconninfoParse(uri.c_str(), &error);
  if (options == nullptr) {
    if (error != nullptr) PQfreemem(error);
    return "PostgreSQL (a connection URI libpq cannot read)";
  }
  std::map<std::string, std::string> given;
  for (PQconninfoOption* o = options; o->keyword != nullptr; ++o) {
    if (o->val != nullptr && *o->val != '\0') given[o->keyword] = o->val;
  }
  PQconninfoFree(options);
  std::string where = "PostgreSQL ";
  if (given.count("user")) where += given["user"] + "@";
  where += given.count("host")       ? given["host"]
           : given.count("hostaddr") ? given["hostaddr"]
                                     : "localhost";
  if (given.count("port")) where += ":" + given["port"];
  if (given.count("dbname")) where += "/" + given["dbname"];
  return where;
}

absl::StatusOr<std::unique_ptr<JobStore>> OpenPostgresJobStore(const std::string& uri) {
  auto store = std::make_unique<PostgresJobStore>();
  if (auto st = store->Open(uri); !st.ok()) return st;
  return store;
}

}  // namespace covplan::server
