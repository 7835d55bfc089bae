// RouteMonitor: follows a robot along its plan (paper §III-F). It tracks progress (a waypoint
// is reached within reach_tolerance_m, in order; each one reached means "record now"), keeps
// the obstacles the robot reports, checks the robot's footprint rectangle (length x width,
// turned along the path) along the rest of the route, and replans only the blocked stretches:
// Detour paths that avoid the navmesh polygons holding obstacles, spliced between the free
// parts, which stay as they were. A waypoint that cannot be reached any more is skipped.
// Unknown space is free, as in the paper. Single-threaded: one monitor per robot session.
#ifndef COVPLAN_CORE_EXECUTION_ROUTE_MONITOR_H_
#define COVPLAN_CORE_EXECUTION_ROUTE_MONITOR_H_

#include <string>
#include <vector>

#include "core/execution/obstacle_map.h"
#include "core/model/navmesh.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

struct MonitorOptions {
  float reach_tolerance_m = 0.3f;
  float footprint_length_m = 1.1f;  // spot
  float footprint_width_m = 0.5f;
  float robot_height_m = 1.0f;
  float check_step_m = 0.1f;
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

  int next_waypoint() const { return next_; }          // == waypoint count when done
  size_t progress_index() const { return progress_; }  // route point the robot has passed
  int waypoint_count() const { return static_cast<int>(waypoint_index_.size()); }
  double distance_left_m() const;
  const std::vector<Eigen::Vector3f>& route() const { return route_; }
  const std::vector<size_t>& waypoint_route_index() const { return waypoint_index_; }
  const std::vector<char>& skipped() const { return skipped_; }

 private:
  // First route index of a blocked stretch at or after `from`, and the index after it.
  bool FindBlocked(size_t from, size_t* first, size_t* last) const;
  bool PoseBlocked(const Eigen::Vector3f& p, const Eigen::Vector3f& heading) const;
  std::vector<MonitorEvent> Replan();

  const NavMesh& navmesh_;
  MonitorOptions o_;
  std::vector<Eigen::Vector3f> route_;
  std::vector<size_t> waypoint_index_;  // route index of each waypoint's base
  std::vector<char> skipped_;
  int next_ = 0;
  size_t progress_ = 0;  // route index the robot has passed
  Eigen::Vector3f robot_ = Eigen::Vector3f::Zero();
  ObstacleMap obstacles_;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_EXECUTION_ROUTE_MONITOR_H_
