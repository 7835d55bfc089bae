// Execution monitoring over loopback: the real server, the real robot session library.
#include <gtest/gtest.h>

#include <cmath>

#include "client/robot/path_follower.h"
#include "client/robot/robot_session.h"
#include "covplan/v1/service.pb.h"
#include "tests/integration/server_process.h"
#include "tests/unit/model/test_meshes.h"

namespace covplan {
namespace {

using robot::RobotSession;

// A planned job on the artificial building, ready to drive.
std::string PlannedJob(remote::RemoteClient& client) {
  auto m = client.Upload("fleet", testing_util::DataPath("artificial_building.obj"));
  EXPECT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(client.WaitForModel(m->name(), 120)->state(), v1::Model::READY);
  v1::PlanOptions o;
  o.mutable_start()->set_x(1.5);
  o.mutable_start()->set_y(1.5);
  auto job = client.CreatePlanJob(m->name(), o);
  EXPECT_TRUE(job.ok()) << job.status();
  EXPECT_EQ(client.Watch(job->name(), nullptr, 120)->state(), v1::Job::SUCCEEDED);
  return job->name();
}

// A simulated robot: drives 0.2 m per update along the latest path from the server.
struct Driver {
  explicit Driver(RobotSession& s) : session(s) {}
  RobotSession& session;
  robot::PathFollower motion;
  bool done = false;
  std::vector<v1::ExecutionEvent> events;

  void Step(const std::vector<Eigen::Vector3f>& obstacles = {}) {
    v1::RobotUpdate u;
    if (motion.have_pose()) *u.mutable_position() = motion.pose();
    for (const auto& o : obstacles) {
      auto* p = u.add_obstacle_points();
      p->set_x(o.x());
      p->set_y(o.y());
      p->set_z(o.z());
    }
    auto answer = session.Send(u);
    ASSERT_TRUE(answer.ok()) << answer.status();
    for (const auto& e : *answer) {
      events.push_back(e);
      motion.Take(e);
      done |= e.kind() == v1::ExecutionEvent::DONE;
    }
    motion.Advance(0.2);
  }
  std::vector<int> Recorded() const {
    std::vector<int> r;
    for (const auto& e : events) {
      if (e.kind() == v1::ExecutionEvent::RECORD) r.push_back(e.waypoint());
    }
    return r;
  }
};

TEST(Execution, CleanRunWithAWifiDropRecordsEveryViewpointOnce) {
  Server server(testing_util::FreshDir("exec_clean"));
  remote::RemoteClient client(server.address());
  const std::string job = PlannedJob(client);
  const auto plan = client.GetPlan(job);
  ASSERT_TRUE(plan.ok());
  RobotSession session(server.address(), job);
  Driver d(session);
  for (int i = 0; i < 5000 && !d.done; ++i) {
    if (i == 40) session.Disconnect();  // Wi-Fi gone; the next update reconnects and resumes
    d.Step();
  }
  EXPECT_TRUE(d.done);
  std::vector<int> expected(plan->viewpoints_size());
  for (int k = 0; k < plan->viewpoints_size(); ++k) expected[k] = k;
  EXPECT_EQ(d.Recorded(), expected) << "every waypoint once, in order";
  EXPECT_FALSE(session.session_id().empty());
  // All the plan's coverage was recorded.
  double coverage = 0;
  for (const auto& e : d.events) {
    if (e.kind() == v1::ExecutionEvent::PROGRESS) coverage = e.coverage_recorded();
  }
  EXPECT_NEAR(coverage, 1.0, 1e-9);
  // RECORD says where the sensor should be.
  for (const auto& e : d.events) {
    if (e.kind() != v1::ExecutionEvent::RECORD) continue;
    EXPECT_NEAR(e.sensor_position().z(), plan->viewpoints(e.waypoint()).position().z(), 1e-6);
  }
}

TEST(Execution, TwoRobotsOnTwoPlansAtOnce) {
  Server server(testing_util::FreshDir("exec_two"));
  remote::RemoteClient client(server.address());
  const std::string job_a = PlannedJob(client), job_b = PlannedJob(client);
  RobotSession a(server.address(), job_a), b(server.address(), job_b);
  Driver da(a), db(b);
  for (int i = 0; i < 5000 && !(da.done && db.done); ++i) {
    if (!da.done) da.Step();
    if (!db.done) db.Step();
  }
  EXPECT_TRUE(da.done && db.done);
  EXPECT_NE(a.session_id(), b.session_id());
  EXPECT_EQ(da.Recorded(), db.Recorded());  // the same plan twice, driven independently
}

TEST(Execution, ObstacleAheadIsReplannedAndMalformedUpdatesAreAnswered) {
  Server server(testing_util::FreshDir("exec_obstacle"));
  remote::RemoteClient client(server.address());
  const std::string job = PlannedJob(client);
  RobotSession session(server.address(), job);
  Driver d(session);
  d.Step();
  // A malformed update: answered with a rejection, the session goes on.
  v1::RobotUpdate bad;
  bad.mutable_position()->set_x(std::nan(""));
  auto answer = session.Send(bad);
  ASSERT_TRUE(answer.ok()) << answer.status();
  ASSERT_FALSE(answer->empty());
  EXPECT_NE(answer->back().reason().find("rejected"), std::string::npos);
  // A pallet across the path 1.5 m ahead.
  for (int i = 0; i < 3; ++i) d.Step();
  const auto& path = d.motion.path();
  ASSERT_GE(path.size(), 2u);
  Eigen::Vector3f ahead(path.back().x(), path.back().y(), path.back().z());
  double travelled = 0;
  for (size_t i = d.motion.along(); i + 1 < path.size(); ++i) {
    const Eigen::Vector3f a(path[i].x(), path[i].y(), path[i].z()),
        b(path[i + 1].x(), path[i + 1].y(), path[i + 1].z());
    if (travelled + (b - a).norm() >= 1.5) {
      ahead = a + (b - a).normalized() * static_cast<float>(1.5 - travelled);
      break;
    }
    travelled += (b - a).norm();
  }
  std::vector<Eigen::Vector3f> pallet;
  for (float t = -0.3f; t <= 0.3f; t += 0.1f) pallet.push_back(ahead + Eigen::Vector3f(t, t, 0.4f));
  d.Step(pallet);
  bool replanned_or_skipped = false;
  for (const auto& e : d.events) {
    replanned_or_skipped |= e.kind() == v1::ExecutionEvent::REPLANNED ||
                            e.kind() == v1::ExecutionEvent::WAYPOINT_SKIPPED;
  }
  EXPECT_TRUE(replanned_or_skipped);
  for (int i = 0; i < 5000 && !d.done; ++i) d.Step();
  EXPECT_TRUE(d.done) << "the rest of the mission completes";
  // An unknown session is refused.
  RobotSession stranger(server.address(), "projects/fleet/jobs/none");
  EXPECT_FALSE(stranger.Send(v1::RobotUpdate()).ok());
}

}  // namespace
}  // namespace covplan
