#include "core/execution/execution_session.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/model/profile_loader.h"
#include "core/plan/plan_builder.h"
#include "core/util/vec3_proto.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

// A plan of the artificial building with what its viewpoints see, shared by the tests.
struct Job {
  std::shared_ptr<const v1::Plan> plan;
  std::shared_ptr<const PlanVisibility> visibility;
};

const Job& ArtificialJob() {
  static const Job job = [] {
    const ModelBundle& bundle = testing_util::ArtificialBundle();
    PlanRequest request;
    request.project_id = "test";
    request.viewpoints.sensor = *LoadSensorProfile("vlp16");
    request.viewpoints.start = Eigen::Vector3f(1.5f, 1.5f, 0);
    Context ctx;
    auto plan = BuildPlan(bundle, request, ctx);
    EXPECT_TRUE(plan.ok()) << plan.status();
    auto vis = PlanVisibility::Compute(bundle, plan->plan, ctx);
    EXPECT_TRUE(vis.ok()) << vis.status();
    return Job{std::make_shared<const v1::Plan>(plan->plan), *vis};
  }();
  return job;
}

ExecutionSession NewSession() {
  const Job& job = ArtificialJob();
  return ExecutionSession(testing_util::ArtificialBundle().nav_layers, job.plan, job.visibility,
                          MonitorOptions());
}

RobotReport At(const Eigen::Vector3f& p) {
  RobotReport r;
  r.position = p;
  return r;
}

// Drives along the session's route in 0.1 m steps; returns every event in order.
std::vector<SessionEvent> Drive(ExecutionSession& s, size_t max_steps = 100000) {
  std::vector<SessionEvent> all;
  size_t i = 0;
  Eigen::Vector3f p = s.monitor().route()[0];
  for (size_t step = 0; step < max_steps && !s.done(); ++step) {
    const auto& route = s.monitor().route();
    if (i + 1 >= route.size()) break;
    const Eigen::Vector3f d = route[i + 1] - p;
    p = d.norm() <= 0.1f ? route[++i] : Eigen::Vector3f(p + 0.1f * d.normalized());
    auto events = s.Apply(At(p));
    EXPECT_TRUE(events.ok()) << events.status();
    for (auto& e : *events) all.push_back(std::move(e));
  }
  return all;
}

TEST(ExecutionSession, ACleanRunRecordsEveryStopAndTheWholeCoverage) {
  ExecutionSession s = NewSession();
  const int n = s.waypoint_count();
  ASSERT_GT(n, 1);
  const SessionEvent first = s.NextWaypoint();
  EXPECT_EQ(first.kind, SessionEvent::kNextWaypoint);
  EXPECT_EQ(first.waypoint, s.monitor().order()[0]);
  EXPECT_GE(first.path.size(), 2u);
  const auto events = Drive(s);
  int records = 0;
  for (size_t i = 0; i < events.size(); ++i) {
    if (events[i].kind != SessionEvent::kRecord) continue;
    ++records;
    const auto& vp = ArtificialJob().plan->viewpoints(events[i].waypoint);
    EXPECT_TRUE(events[i].sensor_position.isApprox(ToVector3f(vp.position())));
    EXPECT_EQ(events[i].sensor_orientation.SerializeAsString(),
              vp.orientation().SerializeAsString());
    if (records < n) {  // the path to the next stop follows each but the last
      ASSERT_LT(i + 1, events.size());
      EXPECT_EQ(events[i + 1].kind, SessionEvent::kNextWaypoint);
      EXPECT_EQ(events[i + 1].waypoint, s.monitor().order()[records]);
      EXPECT_FALSE(events[i + 1].path.empty());
    }
  }
  EXPECT_EQ(records, n);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().kind, SessionEvent::kDone);
  EXPECT_TRUE(s.done());
  const SessionProgress p = s.Progress();
  EXPECT_EQ(p.waypoints_done, n);
  EXPECT_EQ(p.next_waypoint, n);
  EXPECT_DOUBLE_EQ(p.coverage_recorded, 1.0) << "every stop recorded: all it covers is recorded";
  EXPECT_EQ(s.recorded_waypoint_count(), n);
}

TEST(ExecutionSession, AnInvalidReportChangesNothing) {
  ExecutionSession s = NewSession();
  const Eigen::Vector3f start = s.monitor().route()[0];
  RobotReport nan = At(start);
  nan.obstacle_points.emplace_back(std::nanf(""), 0, 0);
  EXPECT_EQ(s.Apply(nan).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.Apply(At(start), s.waypoint_count()).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.Apply(At(start), -1).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.monitor().obstacle_count(), 0u);
  EXPECT_EQ(s.Progress().waypoints_confirmed, 0);
  ASSERT_TRUE(s.Apply(At(start), 0).ok());
  ASSERT_TRUE(s.Apply(At(start), 0).ok());
  EXPECT_EQ(s.Progress().waypoints_confirmed, 1) << "a stop is confirmed once";
}

TEST(ExecutionSession, ASavedSessionRestoredGoesOnTheSame) {
  ExecutionSession s = NewSession();
  Drive(s, 150);  // part of the way: some stops recorded
  ASSERT_TRUE(s.Apply(At(s.monitor().route()[s.monitor().progress_index()]), 0).ok());
  const SessionProgress before = s.Progress();
  ASSERT_GT(before.waypoints_done, 0);
  ASSERT_LT(before.waypoints_done, s.waypoint_count());
  v1::ExecutionSessionState state;
  s.SaveTo(state);
  ExecutionSession r = NewSession();
  ASSERT_TRUE(r.Restore(state).ok());
  const SessionProgress after = r.Progress();
  EXPECT_EQ(after.waypoints_done, before.waypoints_done);
  EXPECT_EQ(after.next_waypoint, before.next_waypoint);
  EXPECT_DOUBLE_EQ(after.coverage_recorded, before.coverage_recorded);
  EXPECT_EQ(after.waypoints_confirmed, 1);
  EXPECT_EQ(r.NextWaypoint().path.front(), s.NextWaypoint().path.front())
      << "the path starts at the robot's saved pose";
}

TEST(ExecutionSession, AMovedStopsSensorMovesWithItsBase) {
  ExecutionSession s = NewSession();
  const int k = s.monitor().order()[0];
  const Eigen::Vector3f base = s.monitor().route()[s.monitor().waypoint_route_index()[k]];
  RobotReport box;
  for (float dx = -0.2f; dx <= 0.2f; dx += 0.1f) {
    for (float dy = -0.2f; dy <= 0.2f; dy += 0.1f) {
      box.obstacle_points.push_back(base + Eigen::Vector3f(dx, dy, 0.5f));
    }
  }
  auto events = s.Apply(box);
  ASSERT_TRUE(events.ok()) << events.status();
  const SessionEvent* moved = nullptr;
  for (const auto& e : *events) {
    if (e.kind == SessionEvent::kMoved) moved = &e;
  }
  ASSERT_NE(moved, nullptr) << "a box on the first stop's base moves it";
  EXPECT_EQ(moved->waypoint, k);
  const auto& vp = ArtificialJob().plan->viewpoints(k);
  const Eigen::Vector3f shift =
      s.monitor().route()[s.monitor().waypoint_route_index()[k]] - ToVector3f(vp.base_position());
  EXPECT_GT(shift.head<2>().norm(), 0.2f);
  EXPECT_TRUE(moved->sensor_position.isApprox(ToVector3f(vp.position()) + shift));
}

}  // namespace
}  // namespace covplan
