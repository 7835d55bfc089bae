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
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/remote/remote_client.h"
#include "client/robot/path_follower.h"
#include "client/robot/robot_session.h"
#include "core/model/building_generator.h"
#include "tests/support/postgres_server.h"
#include "tests/support/run_command.h"
#include "tests/support/sample_plan.h"
#include "tests/support/server_process.h"
#include "tests/support/tcp_forwarder.h"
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

int64_t NowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A fresh database on the PostgreSQL server the test process starts; its URI ("" and a failure
// recorded when there is none). `server`: the server, for tests that stop it.
std::string FreshDatabase(const std::string& name, testing_util::TestPostgres** server = nullptr) {
  std::string error;
  testing_util::TestPostgres* pg = testing_util::TestPostgres::Shared(&error);
  if (pg == nullptr) {
    ADD_FAILURE() << error;
    return "";
  }
  if (server != nullptr) *server = pg;
  auto uri = pg->NewDatabase(name);
  if (!uri.ok()) ADD_FAILURE() << uri.status();
  return uri.value_or("");
}

// 0, 1, ...: a plan's waypoints, each once, in order.
std::vector<int> EveryWaypoint(const v1::Plan& plan) {
  std::vector<int> every(plan.viewpoints_size());
  for (int i = 0; i < plan.viewpoints_size(); ++i) every[i] = i;
  return every;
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
  testing_util::TestPostgres* pg = nullptr;
  const std::string uri = FreshDatabase("server_on_postgres", &pg);
  ASSERT_FALSE(uri.empty());
  const std::string dir = testing_util::FreshDir("pg_server");
  const std::string data = dir + "/data", log = dir + "/server.log";
  fs::create_directories(data);

  // A token made by the admin command in PostgreSQL, used by the server that reads it there.
  const std::string token =
      testing_util::RunCommand(absl::StrCat(COVPLAN_SERVER_BIN, " token create --project fleet ",
                                            "--data-dir ", data, " --store '", uri,
                                            "' 2>/dev/null"))
          .line();
  ASSERT_EQ(token.rfind("cvp_", 0), 0u) << token;
  Server server(data, {"--require-auth", "--store", uri, "--workers", "1"}, log);
  remote::RemoteClient client(server.address(), 60, token);
  auto planned = PlanSampleBuilding(client, "fleet");
  ASSERT_TRUE(planned.ok()) << planned.status();
  auto plan = client.GetPlan(planned->job);
  ASSERT_TRUE(plan.ok()) << plan.status();
  ASSERT_GT(plan->viewpoints_size(), 1);

  // The state is in PostgreSQL, and nowhere else.
  EXPECT_FALSE(fs::exists(data + "/covplan.sqlite"));
  EXPECT_EQ(QueryNumber(uri, "SELECT COUNT(*) FROM jobs WHERE state = 3"), 1);  // SUCCEEDED
  EXPECT_EQ(QueryNumber(uri, "SELECT COUNT(*) FROM models"), 1);
  EXPECT_EQ(QueryNumber(uri, "SELECT COUNT(*) FROM tokens WHERE project = 'fleet'"), 1);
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
  EXPECT_GE(QueryNumber(uri, "SELECT COUNT(*) FROM sessions"), 1);
  server.Stop(SIGKILL);
  server.Start();
  for (int i = 0; i < 5000 && !r.done; ++i) r.Step();
  ASSERT_TRUE(r.done);
  EXPECT_EQ(r.recorded, EveryWaypoint(*plan))
      << "every waypoint once, in order, across the kill (" << recorded_before << " before it)";
  auto after_kill = client.GetPlan(planned->job);
  ASSERT_TRUE(after_kill.ok()) << after_kill.status();
  EXPECT_EQ(after_kill->SerializeAsString(), plan->SerializeAsString());

  // The database restarts under the running server: the server connects again, and the calls
  // that met the cut connection are answered (reads and writes sent again on the new one).
  ASSERT_TRUE(pg->Restart().ok());
  auto job_after = client.GetJob(planned->job);
  ASSERT_TRUE(job_after.ok()) << job_after.status();
  EXPECT_EQ(job_after->state(), v1::Job::SUCCEEDED);
  // With the database down, the replica is not ready (the Service sends no calls to it) but
  // alive; ready again once the database is back.
  const auto readiness_becomes = [&](bool want) {
    for (int i = 0; i < 100; ++i) {
      auto ready = client.Serving("readiness");
      if (ready.ok() && *ready == want) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  };
  EXPECT_TRUE(readiness_becomes(true));
  pg->Stop();
  EXPECT_TRUE(readiness_becomes(false)) << "readiness should follow the store";
  EXPECT_TRUE(*client.Serving()) << "alive all the same";
  ASSERT_TRUE(pg->Run().ok());
  EXPECT_TRUE(readiness_becomes(true));
  auto second = client.CreatePlanJob(planned->model.name(), SampleOptions());
  ASSERT_TRUE(second.ok()) << second.status();
  auto finished = client.Watch(second->name(), nullptr, 120);
  ASSERT_TRUE(finished.ok()) << finished.status();
  EXPECT_EQ(finished->state(), v1::Job::SUCCEEDED) << finished->error();
  EXPECT_EQ(QueryNumber(uri, "SELECT COUNT(*) FROM jobs WHERE state = 3"), 2);
}

// A plan of some seconds on the sample building, so that a replica can be stopped while it runs.
v1::PlanOptions Slow(int seed) {
  v1::PlanOptions o = SampleOptions();
  o.set_candidate_spacing_m(0.2);
  o.set_seed(seed);
  return o;
}

// Waits until the job runs past loading its model; the job as then.
v1::Job WaitUntilPlanning(remote::RemoteClient& client, const std::string& job) {
  v1::Job j;
  for (int i = 0; i < 600; ++i) {
    auto got = client.GetJob(job);
    if (got.ok()) j = *got;
    if (j.state() == v1::Job::RUNNING && j.stage() != "loading model") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return j;
}

// Two covplan-server replicas on one PostgreSQL store and one data folder, as the Kubernetes
// overlay runs them: the work spreads over both; a replica killed with -9 in the middle of a job
// has that job taken over by the other when its lease runs out (attempt 2, once); a replica
// stopped with SIGTERM gives its job back; cancels and watches reach jobs the other replica runs.
TEST(Replicas, TwoReplicasShareTheWorkAndTakeOverTheJobsOfOneThatDies) {
  const std::string uri = FreshDatabase("two_replicas");
  ASSERT_FALSE(uri.empty());
  const std::string dir = testing_util::FreshDir("pg_replicas");
  const std::string data = dir + "/data";
  fs::create_directories(data);
  const auto args = [&](const std::string& id) {
    return std::vector<std::string>{
        "--store",      uri, "--workers",        "1",          "--job-lease-seconds", "2",
        "--replica-id", id,  "--metrics-listen", "127.0.0.1:0"};
  };
  Server a(data, args("replica-a"), dir + "/a.log");
  Server b(data, args("replica-b"), dir + "/b.log");
  std::map<std::string, Server*> replica{{"replica-a", &a}, {"replica-b", &b}};
  remote::RemoteClient ca(a.address(), 10), cb(b.address(), 10);
  std::map<std::string, remote::RemoteClient*> client{{"replica-a", &ca}, {"replica-b", &cb}};
  const auto other = [](const std::string& id) {
    return id == "replica-a" ? std::string("replica-b") : std::string("replica-a");
  };

  // A model uploaded to one replica is READY on both (one store, one bundle folder).
  auto planned = PlanSampleBuilding(ca, "site");
  ASSERT_TRUE(planned.ok()) << planned.status();
  const std::string model = planned->model.name();
  EXPECT_EQ(cb.GetModel(model)->state(), v1::Model::READY);

  // Four jobs created through both replicas are run by both, each once; a watcher on either
  // replica follows any job to its end.
  std::vector<std::string> jobs;
  for (int i = 0; i < 4; ++i) {
    auto job = (i % 2 ? cb : ca).CreatePlanJob(model, Slow(i));
    ASSERT_TRUE(job.ok()) << job.status();
    jobs.push_back(job->name());
  }
  std::set<std::string> ran_on;
  for (int i = 0; i < 4; ++i) {
    int updates = 0;
    auto done = (i % 2 ? ca : cb)
                    .Watch(
                        jobs[i], [&](const v1::Job&) { ++updates; }, 120);
    ASSERT_TRUE(done.ok()) << done.status();
    EXPECT_EQ(done->state(), v1::Job::SUCCEEDED) << done->error();
    EXPECT_EQ(done->attempt(), 1);
    EXPECT_GE(updates, 1);
    ran_on.insert(done->replica());
    std::printf("job %d: %s, %.1f s\n", i, done->replica().c_str(),
                (done->end_time_unix_ms() - done->start_time_unix_ms()) / 1000.0);
  }
  EXPECT_EQ(ran_on, (std::set<std::string>{"replica-a", "replica-b"}));
  // Each replica's metrics say which it is.
  for (Server* server : {&a, &b}) {
    const std::string metrics =
        testing_util::RunCommand(
            absl::StrCat("curl -sf http://127.0.0.1:", server->metrics_port(), "/metrics"))
            .out;
    const std::string id = server == &a ? "replica-a" : "replica-b";
    EXPECT_NE(metrics.find(
                  absl::StrCat("covplan_replica_info{replica=\"", id, "\",store=\"postgres\"} 1")),
              std::string::npos)
        << metrics.substr(0, 2000);
  }

  // kill -9 of the replica running a job: the other one takes it over once the lease (2 s) has
  // run out, and runs it to the end, once.
  auto victim = ca.CreatePlanJob(model, Slow(9));
  ASSERT_TRUE(victim.ok()) << victim.status();
  const v1::Job running = WaitUntilPlanning(cb, victim->name());
  ASSERT_EQ(running.state(), v1::Job::RUNNING) << running.stage();
  const std::string dead = running.replica(), survivor = other(dead);
  replica.at(dead)->Stop(SIGKILL);
  const int64_t killed_ms = NowMs();
  auto taken = client.at(survivor)->Watch(victim->name(), nullptr, 120);
  ASSERT_TRUE(taken.ok()) << taken.status();
  EXPECT_EQ(taken->state(), v1::Job::SUCCEEDED) << taken->error();
  EXPECT_EQ(taken->attempt(), 2);
  EXPECT_EQ(taken->taken_over_from(), dead);
  EXPECT_EQ(taken->replica(), survivor);
  const double takeover_s = (taken->start_time_unix_ms() - killed_ms) / 1000.0;
  std::printf("takeover after kill -9: %.2f s (lease 2 s)\n", takeover_s);
  EXPECT_LT(takeover_s, 8.0);
  EXPECT_TRUE(client.at(survivor)->GetPlan(victim->name()).ok());
  replica.at(dead)->Start();

  // SIGTERM of the replica running a job (a rolling update): it gives the job back, the other
  // runs it (attempt 2, not a takeover).
  auto handed = cb.CreatePlanJob(model, Slow(10));
  ASSERT_TRUE(handed.ok()) << handed.status();
  const v1::Job handing = WaitUntilPlanning(ca, handed->name());
  ASSERT_EQ(handing.state(), v1::Job::RUNNING);
  const std::string stopping = handing.replica(), keeps = other(stopping);
  const int64_t stopped_ms = NowMs();
  replica.at(stopping)->Stop(SIGTERM);
  auto back = client.at(keeps)->Watch(handed->name(), nullptr, 120);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->state(), v1::Job::SUCCEEDED) << back->error();
  EXPECT_EQ(back->attempt(), 2);
  EXPECT_TRUE(back->taken_over_from().empty());
  EXPECT_EQ(back->replica(), keeps);
  std::printf("handed over on SIGTERM: started again %.2f s after the stop\n",
              (back->start_time_unix_ms() - stopped_ms) / 1000.0);
  replica.at(stopping)->Start();

  // A cancel through the replica that does not run the job ends it.
  auto cancelled = ca.CreatePlanJob(model, Slow(11));
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  const v1::Job to_cancel = WaitUntilPlanning(ca, cancelled->name());
  ASSERT_EQ(to_cancel.state(), v1::Job::RUNNING);
  const int64_t asked_ms = NowMs();
  ASSERT_TRUE(client.at(other(to_cancel.replica()))->CancelJob(cancelled->name()).ok());
  auto ended = client.at(other(to_cancel.replica()))->Watch(cancelled->name(), nullptr, 30);
  ASSERT_TRUE(ended.ok()) << ended.status();
  EXPECT_EQ(ended->state(), v1::Job::CANCELLED);  // a 4.5 s plan, cancelled 0.1 s into it
  EXPECT_EQ(ended->cancel_reason(), v1::Job::CANCELLED_BY_REQUEST);
  std::printf("cancel through the other replica: ended %.2f s after CancelJob\n",
              (ended->end_time_unix_ms() - asked_ms) / 1000.0);

  // One request_id sent to both replicas at once (a client's retry through the Service while
  // the first try is on its way): one job.
  std::string first_name, second_name;
  std::thread first([&] {
    auto j = ca.CreatePlanJob(model, Slow(12), "same-request");
    if (j.ok()) first_name = j->name();
  });
  auto j2 = cb.CreatePlanJob(model, Slow(12), "same-request");
  first.join();
  ASSERT_TRUE(j2.ok()) << j2.status();
  second_name = j2->name();
  EXPECT_EQ(first_name, second_name);
  ASSERT_TRUE(cb.Watch(second_name, nullptr, 120).ok());

  // One plan per job that succeeded (the cancelled one has none), one job per request_id.
  EXPECT_EQ(QueryNumber(uri, "SELECT COUNT(*) FROM plans"), 8);
  EXPECT_EQ(QueryNumber(uri, "SELECT COUNT(*) FROM jobs WHERE request_id = 'same-request'"), 1);

  // kill -9 of the replica converting a model: the other converts it once the conversion's
  // lease has run out.
  StoreyBuildingOptions big;
  big.storeys = 2;
  big.width_m = 40;
  big.depth_m = 30;
  const std::string big_path = testing_util::FreshDir("pg_replicas_big") + "/big.obj";
  ASSERT_TRUE(WriteObj(GenerateStoreyBuilding(big), big_path).ok());
  auto converting = ca.Upload("site", big_path);
  ASSERT_TRUE(converting.ok()) << converting.status();
  bool started = false;
  for (int i = 0; i < 500 && !started; ++i) {
    started = ca.GetModel(converting->name())->state() == v1::Model::CONVERTING;
    if (!started) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(started);
  a.Stop(SIGKILL);
  const int64_t converter_killed_ms = NowMs();
  auto converted = cb.WaitForModel(converting->name(), 300);
  ASSERT_TRUE(converted.ok()) << converted.status();
  EXPECT_EQ(converted->state(), v1::Model::READY) << converted->failure_reason();
  std::printf("conversion taken over after kill -9: READY %.1f s after the kill\n",
              (NowMs() - converter_killed_ms) / 1000.0);
  EXPECT_NE(Slurp(dir + "/b.log").find("its conversion's replica is gone"), std::string::npos);
}

// A robot behind a Service: its connection lands on one replica, then (reconnected) on the other,
// then back on the first, which holds an older copy of its session; then that replica is killed.
// The robot records every waypoint once, in order.
TEST(Replicas, ARobotMovingBetweenReplicasGoesOnWhereItWas) {
  const std::string uri = FreshDatabase("robot_replicas");
  ASSERT_FALSE(uri.empty());
  const std::string dir = testing_util::FreshDir("pg_robot_replicas");
  const std::string data = dir + "/data";
  fs::create_directories(data);
  Server a(data, {"--store", uri, "--replica-id", "replica-a"}, dir + "/a.log");
  Server b(data, {"--store", uri, "--replica-id", "replica-b"}, dir + "/b.log");
  remote::RemoteClient client(a.address());
  auto planned = PlanSampleBuilding(client, "fleet");
  ASSERT_TRUE(planned.ok()) << planned.status();
  auto plan = client.GetPlan(planned->job);
  ASSERT_TRUE(plan.ok()) << plan.status();

  testing_util::TcpForwarder service(a.address());
  robot::RobotSession session(service.address(), planned->job);
  Robot r(session);
  const auto drive = [&](int steps) {
    for (int i = 0; i < steps && !r.done; ++i) r.Step();
  };
  drive(25);
  const size_t on_a = r.recorded.size();
  service.set_target(b.address());  // reconnected: to the other replica
  service.CutAll();
  drive(25);
  const size_t on_b = r.recorded.size() - on_a;
  service.set_target(a.address());  // and back, to a replica whose copy is 25 updates old
  service.CutAll();
  drive(25);
  service.set_target(b.address());  // the replica it is on dies
  a.Stop(SIGKILL);
  drive(5000);
  ASSERT_TRUE(r.done);
  EXPECT_EQ(r.recorded, EveryWaypoint(*plan))
      << "every waypoint once, in order (" << on_a << " on a, then " << on_b << " on b)";
  EXPECT_GT(on_a, 0u);
  EXPECT_NE(Slurp(dir + "/b.log").find("resumed from the job store"), std::string::npos);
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
