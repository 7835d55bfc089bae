// covplan-server on a PostgreSQL job store (--store postgres://...), in a database of a server
// the test starts (tests/support/postgres_server.h): models, jobs, plans, tokens and robot
// sessions live in PostgreSQL, not in a SQLite file; they survive kill -9 of covplan-server and
// a restart of the database under a running server.
#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/remote/remote_client.h"
#include "client/robot/path_follower.h"
#include "client/robot/robot_session.h"
#include "tests/support/postgres_server.h"
#include "tests/support/run_command.h"
#include "tests/support/sample_plan.h"
#include "tests/support/server_process.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;

// One number a query answers, or -1.
long long QueryNumber(const std::string& uri, const std::string& sql) {
  PGconn* conn = PQconnectdb(uri.c_str());
  long long n = -1;
  if (PQstatus(conn) == CONNECTION_OK) {
    PGresult* r = PQexec(conn, sql.c_str());
    if (PQresultStatus(r) == PGRES_TUPLES_OK && PQntuples(r) == 1)
      n = std::atoll(PQgetvalue(r, 0, 0));
    PQclear(r);
  }
  PQfinish(conn);
  return n;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A robot that drives the plan 0.2 m per update; the waypoints it was told to record.
struct Robot {
  explicit Robot(robot::RobotSession& s) : session(s) {}
  robot::RobotSession& session;
  robot::PathFollower motion;
  std::vector<int> recorded;
  bool done = false;
  void Step() {
    v1::RobotUpdate u;
    if (motion.have_pose()) *u.mutable_position() = motion.pose();
    auto answer = session.Send(u);
    ASSERT_TRUE(answer.ok()) << answer.status();
    for (const auto& e : *answer) {
      motion.Take(e);
      if (e.kind() == v1::ExecutionEvent::RECORD) recorded.push_back(e.waypoint());
      done |= e.kind() == v1::ExecutionEvent::DONE;
    }
    motion.Advance(0.2);
  }
};

TEST(PostgresStore, AServerOnPostgreSQLPlansSurvivesAKillAndADatabaseRestartAndResumesARobot) {
  std::string error;
  testing_util::TestPostgres* pg = testing_util::TestPostgres::Shared(&error);
  ASSERT_NE(pg, nullptr) << error;
  auto uri = pg->NewDatabase("server_on_postgres");
  ASSERT_TRUE(uri.ok()) << uri.status();
  const std::string dir = testing_util::FreshDir("pg_server");
  const std::string data = dir + "/data", log = dir + "/server.log";
  fs::create_directories(data);

  // A token made by the admin command in PostgreSQL, used by the server that reads it there.
  const std::string token =
      testing_util::RunCommand(absl::StrCat(COVPLAN_SERVER_BIN, " token create --project fleet ",
                                            "--data-dir ", data, " --store '", *uri,
                                            "' 2>/dev/null"))
          .line();
  ASSERT_EQ(token.rfind("cvp_", 0), 0u) << token;
  Server server(data, {"--require-auth", "--store", *uri, "--workers", "1"}, log);
  remote::RemoteClient client(server.address(), 60, token);
  auto planned = PlanSampleBuilding(client, "fleet");
  ASSERT_TRUE(planned.ok()) << planned.status();
  auto plan = client.GetPlan(planned->job);
  ASSERT_TRUE(plan.ok()) << plan.status();
  ASSERT_GT(plan->viewpoints_size(), 1);

  // The state is in PostgreSQL, and nowhere else.
  EXPECT_FALSE(fs::exists(data + "/covplan.sqlite"));
  EXPECT_EQ(QueryNumber(*uri, "SELECT COUNT(*) FROM jobs WHERE state = 3"), 1);  // SUCCEEDED
  EXPECT_EQ(QueryNumber(*uri, "SELECT COUNT(*) FROM models"), 1);
  EXPECT_EQ(QueryNumber(*uri, "SELECT COUNT(*) FROM tokens WHERE project = 'fleet'"), 1);
  EXPECT_NE(Slurp(log).find(absl::StrCat("job store: PostgreSQL covplan@127.0.0.1:", pg->port(),
                                         "/server_on_postgres")),
            std::string::npos);

  // A robot drives part of the plan; covplan-server is killed and started again; the robot
  // goes on where it was, from the session saved in PostgreSQL.
  robot::RobotSession session(server.address(), planned->job, 8, token);
  Robot r(session);
  for (int i = 0; i < 40; ++i) r.Step();
  ASSERT_FALSE(r.recorded.empty()) << "the robot should have recorded before the kill";
  const size_t recorded_before = r.recorded.size();
  EXPECT_GE(QueryNumber(*uri, "SELECT COUNT(*) FROM sessions"), 1);
  server.Stop(SIGKILL);
  server.Start();
  for (int i = 0; i < 5000 && !r.done; ++i) r.Step();
  ASSERT_TRUE(r.done);
  std::vector<int> every(plan->viewpoints_size());
  for (int i = 0; i < plan->viewpoints_size(); ++i) every[i] = i;
  EXPECT_EQ(r.recorded, every) << "every waypoint once, in order, across the kill ("
                               << recorded_before << " before it)";
  auto after_kill = client.GetPlan(planned->job);
  ASSERT_TRUE(after_kill.ok()) << after_kill.status();
  EXPECT_EQ(after_kill->SerializeAsString(), plan->SerializeAsString());

  // The database restarts under the running server: the server connects again, and the calls
  // that met the cut connection are answered (reads and writes sent again on the new one).
  ASSERT_TRUE(pg->Restart().ok());
  auto job_after = client.GetJob(planned->job);
  ASSERT_TRUE(job_after.ok()) << job_after.status();
  EXPECT_EQ(job_after->state(), v1::Job::SUCCEEDED);
  auto second = client.CreatePlanJob(planned->model.name(), SampleOptions());
  ASSERT_TRUE(second.ok()) << second.status();
  auto finished = client.Watch(second->name(), nullptr, 120);
  ASSERT_TRUE(finished.ok()) << finished.status();
  EXPECT_EQ(finished->state(), v1::Job::SUCCEEDED) << finished->error();
  EXPECT_EQ(QueryNumber(*uri, "SELECT COUNT(*) FROM jobs WHERE state = 3"), 2);
}

TEST(PostgresStore, AnUnreachableStoreStopsTheStartAndIsNamedWithoutItsPassword) {
  const std::string data = testing_util::FreshDir("pg_unreachable");
  const auto run = testing_util::RunCommand(absl::StrCat(
      COVPLAN_SERVER_BIN, " --data-dir ", data, " --insecure-no-auth --listen 127.0.0.1:0",
      " --store 'postgresql://covplan:pw-never-shown@127.0.0.1:1/covplan?connect_timeout=2'",
      " 2>&1"));
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(
      run.out.find("cannot connect to the job store (PostgreSQL covplan@127.0.0.1:1/covplan)"),
      std::string::npos)
      << run.out;
  EXPECT_EQ(run.out.find("pw-never-shown"), std::string::npos) << run.out;
  EXPECT_FALSE(fs::exists(data + "/covplan.sqlite"));
}

}  // namespace
}  // namespace covplan
