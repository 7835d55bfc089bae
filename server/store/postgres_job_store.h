// The job store's PostgreSQL backend (server/job_store.h), for replicas that share one store.
// The location is a libpq connection URI ("postgresql://user:password@host:port/db?..."); the
// schema's version is the row of table covplan_schema, and migrations take an advisory lock so
// that replicas starting at once apply each step once.
//
// One connection behind one mutex. A connection that was lost (the database restarted, a network
// cut) is opened again: a read or an upsert that met the lost connection is sent once more on the
// new one; a delete, a token's insert and a transaction are not (UNAVAILABLE: the caller decides).
#ifndef COVPLAN_SERVER_STORE_POSTGRES_JOB_STORE_H_
#define COVPLAN_SERVER_STORE_POSTGRES_JOB_STORE_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "server/job_store.h"

namespace covplan::server {

absl::StatusOr<std::unique_ptr<JobStore>> OpenPostgresJobStore(const std::string& uri);

// "PostgreSQL user@host:port/db": the location without its password, for logs and errors.
std::string DescribePostgresLocation(const std::string& uri);

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_STORE_POSTGRES_JOB_STORE_H_
