// RouteMonitor: follows a robot along its plan (paper §III-F). It tracks progress (a waypoint
// is reached within reach_tolerance_m, in order; each one reached means "record now"), keeps
// the obstacles the robot reports, checks the robot's footprint rectangle (length x width,
// turned along the path) along the rest of the route, and replans only the blocked stretches:
// Detour paths that avoid the navmesh polygons holding obstacles, spliced between the free
// parts, which stay as they were. A waypoint that cannot be reached any more is skipped, and the
// waypoints left are re-ordered (the route stage's TSP over obstacle-avoiding Detour paths from
// the robot) when that makes the rest of the mission shorter; otherwise the route is kept.
// Unknown space is free, as in the paper. Single-threaded: one monitor per robot session.
#ifndef COVPLAN_CORE_EXECUTION_ROUTE_MONITOR_H_
#define COVPLAN_CORE_EXECUTION_ROUTE_MONITOR_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/execution/obstacle_map.h"
#include "core/model/navmesh.h"
#include "covplan/v1/execution.pb.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

struct MonitorOptions {
  float reach_tolerance_m = 0.3f;
  float footprint_length_m = 1.1f;  // spot
  float footprint_width_m = 0.5f;
  float robot_height_m = 1.0f;
  float check_step_m = 0.1f;
  // Re-ordering after a skip: only for up to this many waypoints left (the cost matrix is a
  // Detour path per pair), and only when it saves at least min_reorder_gain_m.
  int max_reorder_waypoints = 48;
  double min_reorder_gain_m = 0.5;
};

struct MonitorEvent {
  enum Kind { kRecord, kReplanned, kSkipped, kDone };
  Kind kind;
  int waypoint = -1;  // index into the plan's viewpoints
  std::string reason;
};

class RouteMonitor {
 public:
  RouteMonitor(const NavMesh& navmesh, const v1::Plan& plan, MonitorOptions options);

  std::vector<MonitorEvent> UpdatePose(const Eigen::Vector3f& position);
  std::vector<MonitorEvent> ObserveObstacles(const std::vector<Eigen::Vector3f>& points);
  // The robot says it cannot go on: the way ahead_m along the route from the robot is taken as
  // blocked (an obstacle bar across the route there, the footprint's width) and replanned.
  std::vector<MonitorEvent> ReportStuck(float ahead_m = 0.6f);

  // The plan's viewpoint index of the next stop; waypoint_count() when every one is handled.
  int next_waypoint() const { return pos_ < waypoint_count() ? order_[pos_] : waypoint_count(); }
  int handled_count() const { return pos_; }           // waypoints reached or skipped
  size_t progress_index() const { return progress_; }  // route point the robot has passed
  int waypoint_count() const { return static_cast<int>(waypoint_index_.size()); }
  const std::vector<int>& order() const { return order_; }  // visiting order of the viewpoints
  double distance_left_m() const;
  const std::vector<Eigen::Vector3f>& route() const { return route_; }
  const std::vector<size_t>& waypoint_route_index() const { return waypoint_index_; }
  const std::vector<char>& skipped() const { return skipped_; }

  // The monitor's whole state, to persist a session, and its restoration onto a monitor built
  // from the same navmesh and plan (InvalidArgument when the state does not fit that plan).
  v1::MonitorState State() const;
  absl::Status Restore(const v1::MonitorState& state);

 private:
  // First route index of a blocked stretch at or after `from`, and the index after it.
  bool FindBlocked(size_t from, size_t* first, size_t* last) const;
  bool PoseBlocked(const Eigen::Vector3f& p, const Eigen::Vector3f& heading) const;
  std::vector<MonitorEvent> Replan();
  // After a skip: the TSP order of the waypoints left, from the robot, on `avoiding` (the
  // navmesh with the obstacles' polygons closed); adopted if shorter than the current order.
  std::vector<MonitorEvent> Reorder(NavMesh& avoiding);

  const NavMesh& navmesh_;
  MonitorOptions o_;
  std::vector<Eigen::Vector3f> route_;
  std::vector<size_t> waypoint_index_;  // route index of each waypoint's base
  std::vector<char> skipped_;
  std::vector<int> order_;  // viewpoint indices in visiting order; route indices increase along it
  int pos_ = 0;             // position in order_ of the next stop
  bool done_ = false;       // DONE was reported
  size_t progress_ = 0;     // route index the robot has passed
  Eigen::Vector3f robot_ = Eigen::Vector3f::Zero();
  ObstacleMap obstacles_;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_EXECUTION_ROUTE_MONITOR_H_
