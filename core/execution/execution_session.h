// ExecutionSession: one robot driving one plan (paper §III-F), without the transport. It wraps
// the RouteMonitor (progress, obstacles, replans) and keeps the coverage bookkeeping:
//
//   recorded: the targets the stops reached so far see (PlanVisibility::visible), as a share
//     of the targets the plan covers;
//   lost: a skipped stop loses the targets no other stop of the plan, still to come or
//     recorded, sees;
//   confirmed: the stops the robot said it recorded (its DATA_RECORDED).
//
// Events come in RouteMonitor's order; a reached stop is followed by the path to the next one.
// A moved stop's sensor is carried along with its base: the plan's sensor pose plus the shift.
// The caller keeps sequence numbers, the session map and persistence (SaveTo / Restore), and
// maps the events to its protocol (server/execution_manager.cc).
//
// Thread safety: none; one caller at a time (the server holds a session's mutex).
#ifndef COVPLAN_CORE_EXECUTION_EXECUTION_SESSION_H_
#define COVPLAN_CORE_EXECUTION_EXECUTION_SESSION_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/execution/plan_visibility.h"
#include "core/execution/route_monitor.h"
#include "covplan/v1/execution.pb.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

struct SessionEvent {
  enum Kind { kNextWaypoint, kRecord, kReplanned, kMoved, kSkipped, kDone };
  Kind kind = kNextWaypoint;
  int waypoint = -1;  // kNextWaypoint, kReplanned: the next stop (waypoint_count() when none)
  std::string reason;
  // kNextWaypoint, kReplanned: from the robot (its last pose, when it sent one) along the route
  // to the next stop.
  std::vector<Eigen::Vector3f> path;
  // kRecord, kMoved: where the stop's sensor is and looks.
  Eigen::Vector3f sensor_position = Eigen::Vector3f::Zero();
  v1::Quaternion sensor_orientation;
  uint32_t lost_target_count = 0;  // kSkipped: targets no other stop sees and none recorded
};

struct SessionProgress {
  int waypoints_done = 0;  // reached or skipped
  int waypoints_total = 0;
  int next_waypoint = 0;  // waypoints_total when none is left
  double distance_left_m = 0;
  double coverage_recorded = 0;  // recorded targets / targets the plan covers
  int waypoints_confirmed = 0;   // stops the robot said it recorded
};

class ExecutionSession {
 public:
  // `plan` and `visibility` are shared by the sessions of one job and must be the plan the
  // visibility was computed for; `layers` is the plan's execution navmesh (ExecutionLayers).
  ExecutionSession(std::shared_ptr<const NavLayers> layers, std::shared_ptr<const v1::Plan> plan,
                   std::shared_ptr<const PlanVisibility> visibility, MonitorOptions options);

  // InvalidArgument for a report with a non-finite number, or a confirmation of a waypoint the
  // plan does not have. Changes nothing.
  absl::Status Check(const RobotReport& report, std::optional<int> confirmed_waypoint) const;
  // Applies one report (Check first; an invalid one changes nothing) and, when the robot says
  // it recorded a stop, confirms it.
  absl::StatusOr<std::vector<SessionEvent>> Apply(const RobotReport& report,
                                                  std::optional<int> confirmed_waypoint = {});

  // The path to the next stop (kNextWaypoint), for the session's first answer.
  SessionEvent NextWaypoint() const;
  SessionProgress Progress() const;
  // The robot's last reported position; none before its first pose.
  std::optional<Eigen::Vector3f> pose() const {
    return have_pose_ ? std::optional<Eigen::Vector3f>(pose_) : std::nullopt;
  }
  bool done() const { return done_; }
  int waypoint_count() const { return monitor_.waypoint_count(); }
  int recorded_waypoint_count() const;  // stops reached, not skipped
  const RouteMonitor& monitor() const { return monitor_; }

  // The session's part of its saved state: pose, done, recorded targets, confirmed waypoints,
  // the monitor. Restore takes a state SaveTo wrote for the same plan.
  void SaveTo(v1::ExecutionSessionState& state) const;
  absl::Status Restore(const v1::ExecutionSessionState& state);

 private:
  Eigen::Vector3f SensorPosition(int waypoint) const;
  void FillPath(SessionEvent& e) const;
  void Record(int waypoint);

  std::shared_ptr<const v1::Plan> plan_;
  std::shared_ptr<const PlanVisibility> visibility_;
  RouteMonitor monitor_;
  Eigen::Vector3f pose_ = Eigen::Vector3f::Zero();
  bool have_pose_ = false;
  bool done_ = false;
  // Stops of the plan that no longer cover target t: the skipped ones that saw it (few: kept
  // sparse, so a session costs kilobytes, not bytes a target).
  std::unordered_map<uint32_t, uint32_t> uncovered_;
  std::vector<bool> recorded_target_;  // a bit a target
  size_t recorded_ = 0;
  std::vector<char> confirmed_;  // per waypoint
  int confirmed_count_ = 0;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_EXECUTION_EXECUTION_SESSION_H_
