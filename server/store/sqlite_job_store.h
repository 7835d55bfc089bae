// The job store's SQLite backend (server/job_store.h): one file with a rollback journal
// (journal_mode=TRUNCATE, synchronous=FULL; not WAL: sqlite_job_store.cc says why), one
// connection behind one mutex. The schema's version is the file's PRAGMA user_version.
#ifndef COVPLAN_SERVER_STORE_SQLITE_JOB_STORE_H_
#define COVPLAN_SERVER_STORE_SQLITE_JOB_STORE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "server/job_store.h"

namespace covplan::server {

absl::StatusOr<std::unique_ptr<JobStore>> OpenSqliteJobStore(const std::string& path);

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_STORE_SQLITE_JOB_STORE_H_
