// A PostgreSQL server for tests, started by the test itself: initdb into a fresh folder under
// /tmp, the server on a free loopback port (TCP only, no socket file), trust authentication for
// user "covplan". A test run as root runs it as user "postgres" (PostgreSQL refuses root). The
// binaries are Debian's (/usr/lib/postgresql/<version>/bin, the newest; COVPLAN_PG_BINDIR
// overrides). Stopped and its folder removed when destroyed; it dies with the test process.
//
// Thread safety: none; one test thread drives it.
#ifndef COVPLAN_TESTS_SUPPORT_POSTGRES_SERVER_H_
#define COVPLAN_TESTS_SUPPORT_POSTGRES_SERVER_H_

#include <sys/types.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace covplan::testing_util {

class TestPostgres {
 public:
  // A new cluster, running; UNAVAILABLE naming what is missing or what the server logged.
  static absl::StatusOr<std::unique_ptr<TestPostgres>> Start();
  // The one cluster of this test process, started on first use (nullptr and the reason in
  // `error` when it cannot start).
  static TestPostgres* Shared(std::string* error);
  ~TestPostgres();

  // A new empty database; its URI.
  absl::StatusOr<std::string> NewDatabase(const std::string& name);
  std::string Uri(const std::string& database) const;
  int port() const { return port_; }

  // Stops the server (fast shutdown: open connections are cut) and starts it again on the same
  // port and data: what a store sees when its database restarts.
  absl::Status Restart();
  void Stop();
  absl::Status Run();  // starts the server on port(); returns once it accepts connections

 private:
  TestPostgres() = default;
  std::string bin_dir_, data_dir_, log_path_;
  uid_t uid_ = 0;  // the user the server runs as (0: this process's)
  gid_t gid_ = 0;
  int port_ = 0;
  pid_t pid_ = -1;
};

}  // namespace covplan::testing_util

#endif  // COVPLAN_TESTS_SUPPORT_POSTGRES_SERVER_H_
