// RouteMonitor: follows a robot along its plan (paper §III-F). It tracks progress (a waypoint is
// reached within reach_tolerance_m, in order; each one reached means "record now"), keeps the
// obstacles the robot reports, and replans around them on the execution navmesh
// (obstacle_navmesh.h), where each obstacle point is cut out as a disc of the robot's radius:
//
//   a leg of the route (from the robot, or the stop before, to a stop) that passes within the
//   robot's radius of an obstacle is replaced by Detour's shortest path around the obstacles;
//   its goal is the stop's base pose, else free floor within reach_tolerance_m of it (the robot
//   there records the stop anyway), else (an obstacle stands on the base, or no way reaches it)
//   the nearest free pose within relocate_radius_m that a path reaches and the caller's
//   StopRelocation accepts (its targets still seen). These are searched around the plan's base
//   pose on every replan of the stop's leg, so a stop moved once comes back at the next one
//   after its base is free again (an obstacle that expires starts no replan by itself);
//   a stop is skipped only when none of these is reachable with the obstacles at their size,
//   and the stops left are then re-ordered (the route stage's TSP) when that is shorter.
//   A robot standing on a sliver of floor an obstacle cut off (it stands close to one) starts
//   its leg back on the route points it came along.
//
// Obstacles not seen again for obstacle_ttl_s expire, and those inside the radius a robot says
// it observed completely, but not among its points, are removed. Unknown space is free, as in
// the paper.
//
// One Apply per robot update; its events come in this order: kRecord (stops reached), kMoved
// and kSkipped (from the replan), at most one kReplanned (the route changed; its reason says
// why), then kDone once, when every stop is handled.
//
// Single-threaded: one monitor per robot session.
#ifndef COVPLAN_CORE_EXECUTION_ROUTE_MONITOR_H_
#define COVPLAN_CORE_EXECUTION_ROUTE_MONITOR_H_

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/execution/obstacle_map.h"
#include "core/execution/obstacle_navmesh.h"
#include "covplan/v1/execution.pb.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

struct MonitorOptions {
  float reach_tolerance_m = 0.3f;
  float footprint_width_m = 0.5f;  // the width of the bar a STUCK report puts ahead
  float stuck_ahead_m = 0.6f;      // and how far ahead along the route
  float obstacle_cell_m = 0.1f;    // one obstacle point per cell (obstacle_map.h)
  double obstacle_ttl_s = 600;     // an obstacle not seen for this long is dropped; 0: never
  float relocate_radius_m = 1.5f;  // how far a stop whose base is blocked may move
  float relocate_step_m = 0.25f;   // candidate poses on rings this far apart
  // Re-ordering after a skip: only for up to this many waypoints left (the cost matrix is a
  // Detour path per pair), and only when it saves at least min_reorder_gain_m.
  int max_reorder_waypoints = 24;
  double min_reorder_gain_m = 0.5;
};

struct MonitorEvent {
  enum Kind { kRecord, kReplanned, kSkipped, kMoved, kDone };
  Kind kind;
  int waypoint = -1;  // index into the plan's viewpoints
  std::string reason;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // kMoved: the stop's new base pose
};

// What one robot update says.
struct RobotReport {
  std::optional<Eigen::Vector3f> position;  // the robot's base
  std::vector<Eigen::Vector3f> obstacle_points;
  // The robot observed everything within this radius of its position (0: not said): obstacles
  // known there that are not among obstacle_points are gone.
  float observed_radius_m = 0;
  bool stuck = false;  // it cannot go on along its path
  double time_s = 0;   // the report's time, for obstacle expiry (0: none; such never expire)
};

// For a stop whose base pose is blocked: free candidate base poses, nearest first; returns the
// index of the one to move the stop to (its targets still seen), or -1 for none.
using StopRelocation =
    std::function<int(int waypoint, const std::vector<Eigen::Vector3f>& candidate_bases)>;

class RouteMonitor {
 public:
  // `layers`: the execution navmesh of the plan's model and robot (NavLayers::Build). Without a
  // relocation, a blocked stop moves to the nearest free candidate.
  RouteMonitor(std::shared_ptr<const NavLayers> layers, const v1::Plan& plan,
               MonitorOptions options, StopRelocation relocation = {});

  std::vector<MonitorEvent> Apply(const RobotReport& report);
  // Apply with one part of a report.
  std::vector<MonitorEvent> UpdatePose(const Eigen::Vector3f& position);
  std::vector<MonitorEvent> ObserveObstacles(const std::vector<Eigen::Vector3f>& points,
                                             double time_s = 0);
  std::vector<MonitorEvent> ReportStuck();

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
  const std::vector<char>& moved() const { return moved_; }
  size_t obstacle_count() const { return obstacles_.size(); }
  // The navmesh with the obstacles cut out; null until the first obstacle came.
  const ObstacleNavMesh* obstacle_navmesh() const { return nav_.get(); }

  // The monitor's whole state, to persist a session, and its restoration onto a monitor built
  // from the same layers and plan (InvalidArgument when the state does not fit that plan).
  v1::MonitorState State() const;
  absl::Status Restore(const v1::MonitorState& state);

 private:
  struct Box {  // x-y bounds and floor heights that new obstacles touch
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
    bool empty() const { return lo.x() > hi.x(); }
  };
  void Progress(const Eigen::Vector3f& position, std::vector<MonitorEvent>& events);
  // Adds points to the obstacle map, then Cut.
  absl::Status AddObstacles(const std::vector<Eigen::Vector3f>& points, double time_s,
                            Box& changed);
  // Judges the points not looked at yet (those over walkable floor the robot can neither step
  // over nor pass under block it) and cuts them out of the navmesh; grows `changed` by them.
  absl::Status Cut(Box& changed);
  absl::Status Forget(const RobotReport& report);
  absl::Status EnsureNavMesh();
  std::vector<Eigen::Vector3f> StuckBar() const;
  bool Blocked(const Eigen::Vector3f& floor_point) const;
  bool LegBlocked(size_t from, size_t to, const Box& changed) const;
  // Blocked() every 5 cm from a (exclusive) to b.
  bool SegmentBlocked(const Eigen::Vector3f& a, const Eigen::Vector3f& b) const;
  // Replans every leg that new obstacles (within `changed`) block; true when the route changed.
  bool Replan(const Box& changed, std::vector<MonitorEvent>& events, std::string& why);
  // Free floor (not within an obstacle's cut) on rings from min_m to max_m around `base`,
  // nearest first.
  std::vector<NavPoint> FreeNear(const Eigen::Vector3f& base, float min_m, float max_m,
                                 float step_m) const;
  // Replaces route_[from..to] by `path` (its first point is route_[from]'s replacement).
  void Splice(size_t from, size_t to, const std::vector<Eigen::Vector3f>& path);
  // After a skip: the TSP order of the waypoints left, from the robot; adopted if shorter.
  bool Reorder(std::string& why);
  float radius() const { return static_cast<float>(layers_->agent().radius_m); }
  float height() const { return static_cast<float>(layers_->agent().height_m); }

  std::shared_ptr<const NavLayers> layers_;
  MonitorOptions o_;
  StopRelocation relocation_;
  std::unique_ptr<ObstacleNavMesh> nav_;  // made when the first obstacle comes
  std::vector<Eigen::Vector3f> route_;
  std::vector<size_t> waypoint_index_;  // route index of each waypoint's base
  // Each waypoint's base pose in the plan: a moved stop's goal is searched around it again on
  // every replan (free floor within reach, relocation within relocate_radius_m), never around
  // where an earlier replan moved it.
  std::vector<Eigen::Vector3f> planned_base_;
  std::vector<char> skipped_, moved_;
  std::vector<int> order_;  // viewpoint indices in visiting order; route indices increase along it
  int pos_ = 0;             // position in order_ of the next stop
  bool done_ = false;       // DONE was reported
  size_t progress_ = 0;     // route index the robot has passed
  Eigen::Vector3f robot_ = Eigen::Vector3f::Zero();
  ObstacleMap obstacles_;
  uint64_t serial_ = 0;  // Apply calls so far
};

}  // namespace covplan

#endif  // COVPLAN_CORE_EXECUTION_ROUTE_MONITOR_H_
