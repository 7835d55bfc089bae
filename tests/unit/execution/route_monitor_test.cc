#include "core/execution/route_monitor.h"

#include <gtest/gtest.h>

#include "core/plan/plan_export.h"
#include "core/route/route_builder.h"
#include "tests/unit/model/test_meshes.h"

namespace covplan {
namespace {

// A plan by hand on the artificial building: start in the west room, stops in the hall and the
// north-east room. The first leg goes through the west door at (6, 3).
v1::Plan HandPlan(const NavMesh& nav, const std::vector<Eigen::Vector3f>& stops_xyz) {
  std::vector<NavPoint> stops;
  for (const auto& p : stops_xyz) stops.push_back(*nav.Snap(p, 0.5));
  auto route = BuildRoute(nav, stops);
  EXPECT_TRUE(route.ok()) << route.status();
  v1::Plan plan;
  for (const auto& p : route->points) SetVec(plan.add_route(), p);
  for (size_t k = 1; k < stops.size(); ++k) {
    auto* v = plan.add_viewpoints();
    SetVec(v->mutable_base_position(), stops[k].position);
    v->set_route_index(route->waypoint_index[k]);
  }
  return plan;
}

// Drives along the route in 0.1 m steps, feeding poses; returns the events in order.
std::vector<MonitorEvent> Drive(RouteMonitor& m, size_t max_steps = 100000) {
  std::vector<MonitorEvent> all;
  size_t i = 0;
  Eigen::Vector3f p = m.route()[0];
  for (size_t step = 0; step < max_steps && m.next_waypoint() < m.waypoint_count(); ++step) {
    const auto& route = m.route();
    if (i + 1 >= route.size()) break;
    const Eigen::Vector3f d = route[i + 1] - p;
    if (d.norm() <= 0.1f) {
      p = route[++i];
    } else {
      p += 0.1f * d.normalized();
    }
    for (auto& e : m.UpdatePose(p)) all.push_back(e);
  }
  return all;
}

const Eigen::Vector3f kWest(2, 2, 0), kHall(9, 4, 0), kNorthEast(9, 9, 0);

TEST(RouteMonitor, CleanRunRecordsEveryWaypointInOrder) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(nav, HandPlan(nav, {kWest, kHall, kNorthEast}), MonitorOptions());
  const auto events = Drive(m);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[0].kind, MonitorEvent::kRecord);
  EXPECT_EQ(events[0].waypoint, 0);
  EXPECT_EQ(events[1].kind, MonitorEvent::kRecord);
  EXPECT_EQ(events[1].waypoint, 1);
  EXPECT_EQ(events[2].kind, MonitorEvent::kDone);
  EXPECT_LT(m.distance_left_m(), 0.5);
}

TEST(RouteMonitor, BlockedDoorIsReplannedThroughAnotherDoorOnlyThere) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  const v1::Plan plan = HandPlan(nav, {kWest, kHall, kNorthEast});
  RouteMonitor m(nav, plan, MonitorOptions());
  const std::vector<Eigen::Vector3f> before = m.route();
  // The first leg uses the west door at x = 6, y = 2.55..3.45.
  bool through_door = false;
  for (const auto& p : before)
    through_door |= std::abs(p.x() - 6) < 0.5f && std::abs(p.y() - 3) < 0.6f;
  ASSERT_TRUE(through_door);
  // A pallet in that doorway.
  std::vector<Eigen::Vector3f> pallet;
  for (float y = 2.6f; y <= 3.4f; y += 0.1f) pallet.emplace_back(6.0f, y, 0.5f);
  const auto events = m.ObserveObstacles(pallet);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events[0].kind, MonitorEvent::kReplanned) << events[0].reason;
  // The new route avoids the doorway, starts where the old one did, and still reaches both
  // waypoints (the second one's leg, after the stretch, is unchanged).
  const auto& after = m.route();
  for (const auto& p : after) {
    EXPECT_FALSE(std::abs(p.x() - 6) < 0.3f && std::abs(p.y() - 3) < 0.5f) << p.transpose();
  }
  EXPECT_EQ(after.front(), before.front());
  EXPECT_EQ(after.back(), before.back());
  double old_len = 0, new_len = 0;
  for (size_t i = 1; i < before.size(); ++i) old_len += (before[i] - before[i - 1]).norm();
  for (size_t i = 1; i < after.size(); ++i) new_len += (after[i] - after[i - 1]).norm();
  EXPECT_GT(new_len, old_len + 2.0) << "the detour through the north-west room is longer";
  const auto drive = Drive(m);
  ASSERT_EQ(drive.size(), 3u);
  EXPECT_EQ(drive[0].waypoint, 0);
  EXPECT_EQ(drive[1].waypoint, 1);
  EXPECT_EQ(drive[2].kind, MonitorEvent::kDone);
}

TEST(RouteMonitor, TheOnlyWayBlockedSkipsTheWaypoint) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  // From the north-west room (1.5, 9): a stop in the north-east room, then one in the hall.
  RouteMonitor m(nav, HandPlan(nav, {{1.5f, 9, 0}, {9, 9, 0}, kHall}), MonitorOptions());
  // Block both ways out of the north-west room: its doors at (3, 6) and (6, 8.8).
  std::vector<Eigen::Vector3f> blocks;
  for (float t = -0.4f; t <= 0.4f; t += 0.1f) {
    blocks.emplace_back(3 + t, 6.0f, 0.5f);
    blocks.emplace_back(6.0f, 8.8f + t, 0.5f);
  }
  const auto events = m.ObserveObstacles(blocks);
  int skipped = 0;
  for (const auto& e : events) skipped += e.kind == MonitorEvent::kSkipped;
  EXPECT_EQ(skipped, 2) << "both stops are outside the closed room";
  EXPECT_EQ(m.skipped()[0] + m.skipped()[1], 2);
  // Every stop skipped: the saved state still restores (a resumed session), and says DONE.
  RouteMonitor resumed(nav, HandPlan(nav, {{1.5f, 9, 0}, {9, 9, 0}, kHall}), MonitorOptions());
  ASSERT_TRUE(resumed.Restore(m.State()).ok()) << resumed.Restore(m.State());
  const auto done = resumed.UpdatePose({1.5f, 9, 0});
  ASSERT_EQ(done.size(), 1u);
  EXPECT_EQ(done[0].kind, MonitorEvent::kDone);
}

// A session persisted mid-mission (after a replan) and restored onto a fresh monitor goes on
// exactly as the original would.
TEST(RouteMonitor, StateRestoredOnAFreshMonitorContinuesTheSame) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  const v1::Plan plan = HandPlan(nav, {kWest, kHall, kNorthEast});
  RouteMonitor a(nav, plan, MonitorOptions());
  std::vector<Eigen::Vector3f> pallet;
  for (float y = 2.6f; y <= 3.4f; y += 0.1f) pallet.emplace_back(6.0f, y, 0.5f);
  ASSERT_FALSE(a.ObserveObstacles(pallet).empty());
  a.UpdatePose(a.route()[3]);
  RouteMonitor b(nav, plan, MonitorOptions());
  ASSERT_TRUE(b.Restore(a.State()).ok());
  EXPECT_EQ(b.route(), a.route());
  EXPECT_EQ(b.waypoint_route_index(), a.waypoint_route_index());
  EXPECT_EQ(b.progress_index(), a.progress_index());
  EXPECT_NEAR(b.distance_left_m(), a.distance_left_m(), 1e-4);
  // The restored monitor keeps the obstacles: observing them again changes nothing.
  EXPECT_TRUE(b.ObserveObstacles(pallet).empty());
  const auto ea = Drive(a), eb = Drive(b);
  ASSERT_EQ(ea.size(), eb.size());
  for (size_t i = 0; i < ea.size(); ++i) {
    EXPECT_EQ(ea[i].kind, eb[i].kind);
    EXPECT_EQ(ea[i].waypoint, eb[i].waypoint);
  }
  // A state of another plan is refused, and leaves the monitor as it was.
  RouteMonitor c(nav, HandPlan(nav, {kWest, kHall}), MonitorOptions());
  const auto before = c.route();
  EXPECT_EQ(c.Restore(a.State()).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(c.route(), before);
}

// The robot stands in the obstacle's footprint (the first pose of the stretch is blocked): the
// new way starts where the robot is, and the mission completes.
TEST(RouteMonitor, FirstPoseBlockedReplansFromTheRobot) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(nav, HandPlan(nav, {kWest, kHall, kNorthEast}), MonitorOptions());
  const Eigen::Vector3f robot = m.route()[0];
  m.UpdatePose(robot);
  // Something 0.4 m ahead of the robot, inside its 1.1 m footprint.
  const Eigen::Vector3f ahead = robot + 0.4f * (m.route()[1] - robot).normalized();
  const auto events = m.ObserveObstacles({ahead + Eigen::Vector3f(0, 0, 0.5f)});
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events[0].kind, MonitorEvent::kReplanned) << events[0].reason;
  EXPECT_LT((m.route()[0] - robot).norm(), 0.5f) << "the new way starts at the robot";
  const auto drive = Drive(m);
  ASSERT_FALSE(drive.empty());
  EXPECT_EQ(drive.back().kind, MonitorEvent::kDone);
}

// The last stop is blocked while the robot is already past every other one: it is skipped and
// the mission is DONE on the next pose, not waiting forever for a stop that will never come.
TEST(RouteMonitor, LastPoseBlockedSkipsItAndFinishes) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(nav, HandPlan(nav, {kWest, kHall, kNorthEast}), MonitorOptions());
  const Eigen::Vector3f hall = m.route()[m.waypoint_route_index()[0]];
  auto first = m.UpdatePose(hall);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].kind, MonitorEvent::kRecord);
  const Eigen::Vector3f last = m.route().back();
  const auto events = m.ObserveObstacles({last + Eigen::Vector3f(0, 0, 0.5f)});
  bool skipped = false;
  for (const auto& e : events) skipped |= e.kind == MonitorEvent::kSkipped && e.waypoint == 1;
  EXPECT_TRUE(skipped);
  const auto next = m.UpdatePose(hall);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].kind, MonitorEvent::kDone);
  EXPECT_TRUE(m.UpdatePose(hall).empty()) << "DONE is said once";
}

// A skip re-orders what is left when that is shorter: the plan goes west room -> north-east
// room -> north-west room -> back to the west room; with the north-west room closed, the stop
// in the west room comes first, then the north-east room, instead of crossing the building and
// coming back.
TEST(RouteMonitor, SkipReordersTheWaypointsLeftWhenShorter) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  const Eigen::Vector3f west_again(4.5f, 1.5f, 0);
  RouteMonitor m(nav, HandPlan(nav, {kWest, kNorthEast, {1.5f, 9, 0}, west_again}),
                 MonitorOptions());
  const double before_m = m.distance_left_m();
  std::vector<Eigen::Vector3f> blocks;
  for (float t = -0.4f; t <= 0.4f; t += 0.1f) {
    blocks.emplace_back(3 + t, 6.0f, 0.5f);
    blocks.emplace_back(6.0f, 8.8f + t, 0.5f);
  }
  const auto events = m.ObserveObstacles(blocks);
  bool skipped = false, reordered = false;
  for (const auto& e : events) {
    skipped |= e.kind == MonitorEvent::kSkipped && e.waypoint == 1;
    reordered |= e.kind == MonitorEvent::kReplanned && e.reason.find("re-ordered") == 0;
  }
  ASSERT_TRUE(skipped);
  ASSERT_TRUE(reordered);
  EXPECT_EQ(m.next_waypoint(), 2) << "the west-room stop first now";
  EXPECT_EQ(m.handled_count(), 1) << "the skipped stop counts as handled";
  EXPECT_LT(m.distance_left_m(), before_m);
  const auto drive = Drive(m);
  ASSERT_EQ(drive.size(), 3u);
  EXPECT_EQ(drive[0].waypoint, 2);
  EXPECT_EQ(drive[1].waypoint, 0);
  EXPECT_EQ(drive[2].kind, MonitorEvent::kDone);
  // The state keeps the new order.
  RouteMonitor restored(nav, HandPlan(nav, {kWest, kNorthEast, {1.5f, 9, 0}, west_again}),
                        MonitorOptions());
  ASSERT_TRUE(restored.Restore(m.State()).ok());
  EXPECT_EQ(restored.order(), m.order());
}

TEST(ObstacleMap, FootprintTest) {
  ObstacleMap map;
  map.Add({1.0f, 0.0f, 0.3f});
  // A 1.1 x 0.5 m robot at the origin heading +x reaches x = 0.55: free; heading +x at 0.6: hit.
  EXPECT_FALSE(map.Blocks({0, 0, 0}, 0, 1.1f, 0.5f, 1.0f));
  EXPECT_TRUE(map.Blocks({0.6f, 0, 0}, 0, 1.1f, 0.5f, 1.0f));
  // Turned 90°, the same robot is 0.5 m long along x: free at 0.6.
  EXPECT_FALSE(map.Blocks({0.6f, 0, 0}, static_cast<float>(M_PI / 2), 1.1f, 0.5f, 1.0f));
  // Another storey's obstacle does not count.
  EXPECT_FALSE(map.Blocks({0.6f, 0, 3.0f}, 0, 1.1f, 0.5f, 1.0f));
}

}  // namespace
}  // namespace covplan
