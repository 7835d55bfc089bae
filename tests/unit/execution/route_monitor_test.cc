#include "core/execution/route_monitor.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "core/execution/plan_visibility.h"
#include "core/model/profile_loader.h"
#include "core/plan/plan_builder.h"
#include "core/plan/plan_export.h"
#include "core/route/route_builder.h"
#include "tests/support/test_meshes.h"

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

std::shared_ptr<const NavLayers> Layers() { return testing_util::ArtificialBundle().nav_layers; }

int Count(const std::vector<MonitorEvent>& events, MonitorEvent::Kind kind) {
  return static_cast<int>(std::count_if(events.begin(), events.end(),
                                        [&](const MonitorEvent& e) { return e.kind == kind; }));
}

// The points a lidar sees of a box standing on the floor: its four sides, every 0.1 m.
std::vector<Eigen::Vector3f> BoxPoints(const Eigen::Vector3f& centre, float size_m,
                                       float height_m = 0.6f) {
  std::vector<Eigen::Vector3f> out;
  const float h = 0.5f * size_m;
  for (float z = 0.25f; z <= height_m + 1e-3f; z += 0.1f) {
    for (float t = -h; t <= h + 1e-3f; t += 0.1f) {
      out.push_back(centre + Eigen::Vector3f(t, -h, z));
      out.push_back(centre + Eigen::Vector3f(t, h, z));
      out.push_back(centre + Eigen::Vector3f(-h, t, z));
      out.push_back(centre + Eigen::Vector3f(h, t, z));
    }
  }
  return out;
}

float MinFlatDistance(const std::vector<Eigen::Vector3f>& route, const Eigen::Vector3f& p,
                      size_t from = 0) {
  float best = 1e9f;
  for (size_t i = from; i + 1 < route.size(); ++i) {
    const Eigen::Vector2f a = route[i].head<2>(), b = route[i + 1].head<2>(), q = p.head<2>();
    const Eigen::Vector2f d = b - a;
    const float t =
        d.squaredNorm() > 0 ? std::clamp((q - a).dot(d) / d.squaredNorm(), 0.f, 1.f) : 0;
    best = std::min(best, (a + t * d - q).norm());
  }
  return best;
}

TEST(RouteMonitor, CleanRunRecordsEveryWaypointInOrder) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kHall, kNorthEast}), MonitorOptions());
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
  RouteMonitor m(Layers(), plan, MonitorOptions());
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
  RouteMonitor m(Layers(), HandPlan(nav, {{1.5f, 9, 0}, {9, 9, 0}, kHall}), MonitorOptions());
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
  for (const auto& e : events) {
    if (e.kind == MonitorEvent::kSkipped) {
      EXPECT_NE(e.reason.find("no way around"), std::string::npos) << e.reason;
    }
  }
  ASSERT_EQ(events.back().kind, MonitorEvent::kDone) << "every stop handled: DONE at once";
  // Every stop skipped: the saved state still restores (a resumed session), already DONE.
  RouteMonitor resumed(Layers(), HandPlan(nav, {{1.5f, 9, 0}, {9, 9, 0}, kHall}), MonitorOptions());
  ASSERT_TRUE(resumed.Restore(m.State()).ok()) << resumed.Restore(m.State());
  EXPECT_TRUE(resumed.UpdatePose({1.5f, 9, 0}).empty());
  EXPECT_EQ(resumed.next_waypoint(), resumed.waypoint_count());
}

// A session persisted mid-mission (after a replan) and restored onto a fresh monitor goes on
// exactly as the original would.
TEST(RouteMonitor, StateRestoredOnAFreshMonitorContinuesTheSame) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  const v1::Plan plan = HandPlan(nav, {kWest, kHall, kNorthEast});
  RouteMonitor a(Layers(), plan, MonitorOptions());
  std::vector<Eigen::Vector3f> pallet;
  for (float y = 2.6f; y <= 3.4f; y += 0.1f) pallet.emplace_back(6.0f, y, 0.5f);
  ASSERT_FALSE(a.ObserveObstacles(pallet).empty());
  a.UpdatePose(a.route()[3]);
  RouteMonitor b(Layers(), plan, MonitorOptions());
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
  RouteMonitor c(Layers(), HandPlan(nav, {kWest, kHall}), MonitorOptions());
  const auto before = c.route();
  EXPECT_EQ(c.Restore(a.State()).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(c.route(), before);
}

// The robot stands in the obstacle's footprint (the first pose of the stretch is blocked): the
// new way starts where the robot is, and the mission completes.
TEST(RouteMonitor, FirstPoseBlockedReplansFromTheRobot) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kHall, kNorthEast}), MonitorOptions());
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

// An obstacle on the last stop's base pose while the robot is past every other one: the stop
// moves to the nearest free pose (no relocation rule given) and the robot drives there.
TEST(RouteMonitor, ObstacleOnTheLastStopMovesIt) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kHall, kNorthEast}), MonitorOptions());
  const Eigen::Vector3f hall = m.route()[m.waypoint_route_index()[0]];
  auto first = m.UpdatePose(hall);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].kind, MonitorEvent::kRecord);
  const Eigen::Vector3f last = m.route().back();
  const auto events = m.ObserveObstacles(BoxPoints(last, 0.3f));
  ASSERT_EQ(Count(events, MonitorEvent::kMoved), 1);
  EXPECT_EQ(Count(events, MonitorEvent::kSkipped), 0);
  EXPECT_EQ(Count(events, MonitorEvent::kReplanned), 1);
  const Eigen::Vector3f moved = m.route()[m.waypoint_route_index()[1]];
  EXPECT_GT((moved - last).head<2>().norm(), 0.3f) << "off the box";
  EXPECT_LE((moved - last).head<2>().norm(), 1.5f);
  EXPECT_TRUE(m.moved()[1]);
  const auto drive = Drive(m);
  ASSERT_EQ(drive.size(), 2u);
  EXPECT_EQ(drive[0].waypoint, 1);
  EXPECT_EQ(drive[1].kind, MonitorEvent::kDone);
  EXPECT_TRUE(m.UpdatePose(moved).empty()) << "DONE is said once";
}

// A moved stop's goal is searched around its planned pose on every replan, not around where the
// last replan put it: with the box on its base gone, the next replan of its leg brings it back.
TEST(RouteMonitor, AMovedStopGoesBackToItsPlannedPoseOnceItIsFree) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kHall, kNorthEast}), MonitorOptions());
  const size_t hall_index = m.waypoint_route_index()[0];
  const Eigen::Vector3f hall = m.route()[hall_index];
  ASSERT_EQ(Count(m.UpdatePose(hall), MonitorEvent::kRecord), 1);
  const Eigen::Vector3f last = m.route().back();
  ASSERT_EQ(Count(m.ObserveObstacles(BoxPoints(last, 0.3f), 10.0), MonitorEvent::kMoved), 1);
  ASSERT_TRUE(m.moved()[1]);
  // The robot, still in the hall, sees the box's place empty: the box is forgotten.
  RobotReport seen;
  seen.position = hall;
  seen.time_s = 11;
  seen.observed_radius_m = (last - hall).head<2>().norm() + 1;
  m.Apply(seen);
  ASSERT_EQ(m.obstacle_count(), 0u);
  // A box on the leg 1.5 m on from the hall: the leg is replanned, and its goal is the base.
  const size_t stop = m.waypoint_route_index()[1];
  Eigen::Vector3f box = hall;
  for (size_t i = hall_index + 1; i <= stop; ++i) {
    if ((m.route()[i] - hall).norm() > 1.5f) {
      box = hall + 1.5f * (m.route()[i] - hall).normalized();
      break;
    }
  }
  ASSERT_LT(MinFlatDistance(m.route(), box), 0.05f);
  const auto events = m.ObserveObstacles(BoxPoints(box, 0.3f), 12.0);
  ASSERT_EQ(Count(events, MonitorEvent::kMoved), 1);
  EXPECT_EQ(Count(events, MonitorEvent::kSkipped), 0);
  const auto moved = std::find_if(events.begin(), events.end(), [](const MonitorEvent& e) {
    return e.kind == MonitorEvent::kMoved;
  });
  EXPECT_EQ(moved->waypoint, 1);
  EXPECT_LT((moved->position - last).head<2>().norm(), 0.06f);
  EXPECT_NE(moved->reason.find("free again"), std::string::npos) << moved->reason;
  EXPECT_FALSE(m.moved()[1]);
  EXPECT_LT((m.route()[m.waypoint_route_index()[1]] - last).head<2>().norm(), 0.06f);
  const auto drive = Drive(m);
  EXPECT_EQ(Count(drive, MonitorEvent::kRecord), 1);
  EXPECT_EQ(drive.back().kind, MonitorEvent::kDone);
}

// A box on a stop's base pose in a real plan: the stop moves to a free pose from which the
// targets only it sees are still seen (98 % of them: moving a sensor loses a few grazing ones),
// and the mission records every stop.
TEST(RouteMonitor, BoxOnAStopsBaseMovesItWhereItsTargetsAreStillSeen) {
  const ModelBundle& bundle = testing_util::ArtificialBundle();
  PlanRequest request;
  request.project_id = "test";
  request.viewpoints.sensor = *LoadSensorProfile("vlp16");
  request.viewpoints.start = Eigen::Vector3f(1.5f, 1.5f, 0);
  Context ctx;
  auto plan = BuildPlan(bundle, request, ctx);
  ASSERT_TRUE(plan.ok()) << plan.status();
  auto vis = PlanVisibility::Compute(bundle, plan->plan, ctx);
  ASSERT_TRUE(vis.ok()) << vis.status();
  RouteMonitor m(bundle.nav_layers, plan->plan, MonitorOptions(), (*vis)->Relocation());
  // The stop with the most targets only it sees.
  int k = -1;
  size_t own_max = 0;
  std::vector<uint32_t> own;
  for (int w = 0; w < m.waypoint_count(); ++w) {
    std::vector<uint32_t> o;
    for (uint32_t t : (*vis)->visible(w)) {
      if ((*vis)->cover_count(t) == 1) o.push_back(t);
    }
    if (o.size() > own_max) {
      own_max = o.size();
      k = w;
      own = o;
    }
  }
  ASSERT_GE(k, 0);
  const Eigen::Vector3f base = m.route()[m.waypoint_route_index()[k]];
  const auto events = m.ObserveObstacles(BoxPoints(base, 0.4f));
  ASSERT_EQ(Count(events, MonitorEvent::kMoved), 1);
  EXPECT_EQ(Count(events, MonitorEvent::kSkipped), 0);
  const Eigen::Vector3f moved = m.route()[m.waypoint_route_index()[k]];
  EXPECT_GT((moved - base).head<2>().norm(), 0.3f);
  const auto seen = (*vis)->VisibleFrom(k, {moved});
  std::vector<uint32_t> kept;
  std::set_intersection(seen[0].begin(), seen[0].end(), own.begin(), own.end(),
                        std::back_inserter(kept));
  EXPECT_GE(kept.size(), 0.98 * own.size())
      << "the moved stop still sees the " << own.size() << " targets only it sees";
  const auto drive = Drive(m);
  EXPECT_EQ(Count(drive, MonitorEvent::kRecord), m.waypoint_count());
  EXPECT_EQ(drive.back().kind, MonitorEvent::kDone);
}

// The robot nearer the next stop than the route point before it, but not yet within the reach
// tolerance (the monitor's progress is at the stop already): a box then put on the stop still
// moves it, and a box's column of points makes one cut per half robot height, not one a point.
TEST(RouteMonitor, ObstacleOnTheNextStopIsSeenJustBeforeIt) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kHall, kNorthEast}), MonitorOptions());
  const size_t stop = m.waypoint_route_index()[0];
  ASSERT_GT(stop, 0u);
  const Eigen::Vector3f base = m.route()[stop];
  const Eigen::Vector3f before = m.route()[stop - 1];
  ASSERT_GT((base - before).norm(), 1.5f);
  const Eigen::Vector3f robot = base + 0.8f * (before - base).normalized();
  EXPECT_TRUE(m.UpdatePose(robot).empty());
  ASSERT_EQ(m.progress_index(), stop) << "progress at the stop, the stop not reached";
  const auto events = m.ObserveObstacles(BoxPoints(base, 0.3f));
  EXPECT_EQ(Count(events, MonitorEvent::kMoved), 1);
  EXPECT_EQ(Count(events, MonitorEvent::kSkipped), 0);
  ASSERT_NE(m.obstacle_navmesh(), nullptr);
  // 16 columns of 4 side points each, heights 0.25 to 0.55 m: one cut a column.
  EXPECT_LE(m.obstacle_navmesh()->obstacle_count(), 16u);
  const auto drive = Drive(m);
  EXPECT_EQ(Count(drive, MonitorEvent::kRecord), 2);
}

// A 0.3 m box in the open hall, on the route: a detour around it, no stop skipped, and the
// new route keeps the robot's radius from the box.
TEST(RouteMonitor, BoxInAnOpenRoomIsDrivenAroundNotSkipped) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kHall, kNorthEast, {12, 4, 0}}), MonitorOptions());
  // A point of the first leg inside the hall, 1.5 m before the hall stop.
  const size_t stop = m.waypoint_route_index()[0];
  Eigen::Vector3f box = m.route()[stop];
  for (size_t i = stop; i > 0; --i) {
    if ((m.route()[i - 1] - m.route()[stop]).norm() > 1.5f) {
      box = m.route()[stop] + 1.5f * (m.route()[i - 1] - m.route()[stop]).normalized();
      break;
    }
  }
  ASSERT_LT(MinFlatDistance(m.route(), box), 0.05f);
  const auto events = m.ObserveObstacles(BoxPoints(box, 0.3f));
  EXPECT_EQ(Count(events, MonitorEvent::kSkipped), 0);
  EXPECT_EQ(Count(events, MonitorEvent::kReplanned), 1);
  const float radius = static_cast<float>(Layers()->agent().radius_m);
  EXPECT_GT(MinFlatDistance(m.route(), box), 0.15f + radius - 0.08f);
  const auto drive = Drive(m);
  EXPECT_EQ(Count(drive, MonitorEvent::kRecord), 3);
  EXPECT_EQ(drive.back().kind, MonitorEvent::kDone);
}

// Obstacles on three legs at once: one REPLANNED for the update, saying how many legs.
TEST(RouteMonitor, OneReplannedPerUpdate) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kHall, kNorthEast, {1.5f, 9, 0}}),
                 MonitorOptions());
  std::vector<Eigen::Vector3f> points;
  for (int k = 0; k < 3; ++k) {
    const size_t a = k == 0 ? 0 : m.waypoint_route_index()[k - 1];
    const size_t b = m.waypoint_route_index()[k];
    for (const auto& p : BoxPoints(m.route()[(a + b) / 2], 0.2f)) points.push_back(p);
  }
  const auto events = m.ObserveObstacles(points);
  ASSERT_EQ(Count(events, MonitorEvent::kReplanned), 1);
  EXPECT_EQ(Count(events, MonitorEvent::kSkipped), 0);
  EXPECT_EQ(Drive(m).back().kind, MonitorEvent::kDone);
}

// STUCK twice at the same place: the first puts a bar ahead and replans, the second finds the
// bar known already and changes nothing.
TEST(RouteMonitor, StuckIsHandledOncePerPlace) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kHall, kNorthEast}), MonitorOptions());
  // In the hall, 3 m before the hall stop.
  const size_t stop = m.waypoint_route_index()[0];
  size_t at = stop;
  while (at > 0 && (m.route()[at] - m.route()[stop]).norm() < 3.0f) --at;
  m.UpdatePose(m.route()[at]);
  const auto first = m.ReportStuck();
  EXPECT_EQ(Count(first, MonitorEvent::kReplanned), 1);
  EXPECT_EQ(Count(first, MonitorEvent::kSkipped), 0);
  const auto route = m.route();
  const auto second = m.ReportStuck();
  EXPECT_EQ(Count(second, MonitorEvent::kSkipped), 0);
  EXPECT_LE(Count(second, MonitorEvent::kReplanned), 1);
  EXPECT_EQ(Drive(m).back().kind, MonitorEvent::kDone);
}

// STUCK 0.5 m before the first stop: the stop moves off the bar, nothing is skipped.
TEST(RouteMonitor, StuckJustBeforeAStopSkipsNothing) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kHall, kNorthEast, {1.5f, 9, 0}}),
                 MonitorOptions());
  const size_t stop = m.waypoint_route_index()[0];
  size_t at = stop;
  while (at > 0 && (m.route()[at] - m.route()[stop]).norm() < 0.5f) --at;
  const Eigen::Vector3f robot =
      m.route()[stop] + 0.5f * (m.route()[at] - m.route()[stop]).normalized();
  m.UpdatePose(robot);
  const auto events = m.ReportStuck();
  EXPECT_EQ(Count(events, MonitorEvent::kSkipped), 0);
  EXPECT_LE(Count(events, MonitorEvent::kReplanned), 1);
  const auto drive = Drive(m);
  EXPECT_EQ(Count(drive, MonitorEvent::kRecord), 3);
}

// Obstacles are forgotten when the robot sees their place free, and when they expire.
TEST(RouteMonitor, ObstaclesSeenFreeOrTooOldAreDropped) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  MonitorOptions o;
  o.obstacle_ttl_s = 60;
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kHall, kNorthEast}), o);
  m.ObserveObstacles(BoxPoints(Eigen::Vector3f(9, 2, 0), 0.3f), 100.0);
  m.ObserveObstacles(BoxPoints(Eigen::Vector3f(9, 6, 0), 0.3f), 130.0);
  const size_t both = m.obstacle_count();
  ASSERT_GT(both, 0u);
  // At t = 170 the first box is 70 s old: gone; the second stays.
  RobotReport r;
  r.time_s = 170;
  r.position = Eigen::Vector3f(9, 5, 0);
  m.Apply(r);
  EXPECT_LT(m.obstacle_count(), both);
  EXPECT_GT(m.obstacle_count(), 0u);
  // The robot beside the second box says it saw everything within 3 m: nothing is there.
  r.observed_radius_m = 3;
  r.time_s = 171;
  m.Apply(r);
  EXPECT_EQ(m.obstacle_count(), 0u);
}

// A skip re-orders what is left when that is shorter: the plan goes west room -> north-east
// room -> north-west room -> back to the west room; with the north-west room closed, the stop
// in the west room comes first, then the north-east room, instead of crossing the building and
// coming back.
TEST(RouteMonitor, SkipReordersTheWaypointsLeftWhenShorter) {
  const auto& nav = *testing_util::ArtificialBundle().navmesh;
  const Eigen::Vector3f west_again(4.5f, 1.5f, 0);
  RouteMonitor m(Layers(), HandPlan(nav, {kWest, kNorthEast, {1.5f, 9, 0}, west_again}),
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
    reordered |=
        e.kind == MonitorEvent::kReplanned && e.reason.find("re-ordered") != std::string::npos;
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
  RouteMonitor restored(Layers(), HandPlan(nav, {kWest, kNorthEast, {1.5f, 9, 0}, west_again}),
                        MonitorOptions());
  ASSERT_TRUE(restored.Restore(m.State()).ok());
  EXPECT_EQ(restored.order(), m.order());
}

TEST(ObstacleMap, BlocksTheFloorsWithinTheRobotsHeight) {
  ObstacleMap map;
  map.Add({1.0f, 0.0f, 0.5f}, 0);
  map.Add({1.05f, 0.02f, 0.52f}, 1);  // the same cell: kept once, seen later
  EXPECT_EQ(map.size(), 1u);
  EXPECT_TRUE(map.Blocks({0.8f, 0, 0}, 0.3f, 1.0f));
  EXPECT_FALSE(map.Blocks({0.6f, 0, 0}, 0.3f, 1.0f)) << "0.4 m away, radius 0.3 m";
  EXPECT_FALSE(map.Blocks({0.8f, 0, 3.0f}, 0.3f, 1.0f)) << "another storey's floor";
  EXPECT_FALSE(map.Blocks({0.8f, 0, -1.2f}, 0.3f, 1.0f)) << "high above the floor below";
  map.RemoveIf([](const ObstaclePoint& o) { return o.seen_s < 2; }, [](const ObstaclePoint&) {});
  EXPECT_EQ(map.size(), 0u);
}

}  // namespace
}  // namespace covplan
