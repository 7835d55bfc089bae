#include "core/execution/execution_session.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "core/util/vec3_proto.h"

namespace covplan {

ExecutionSession::ExecutionSession(std::shared_ptr<const NavLayers> layers,
                                   std::shared_ptr<const v1::Plan> plan,
                                   std::shared_ptr<const PlanVisibility> visibility,
                                   MonitorOptions options)
    : plan_(std::move(plan)),
      visibility_(std::move(visibility)),
      monitor_(std::move(layers), *plan_, options, visibility_->Relocation()),
      recorded_target_(visibility_->target_count(), false),
      confirmed_(plan_->viewpoints_size(), 0) {}

absl::Status ExecutionSession::Check(const RobotReport& report,
                                     std::optional<int> confirmed_waypoint) const {
  if ((report.position && !report.position->allFinite()) ||
      !std::isfinite(report.observed_radius_m) || !std::isfinite(report.time_s)) {
    return absl::InvalidArgumentError("position, observed radius and time must be finite");
  }
  for (const auto& q : report.obstacle_points) {
    if (!q.allFinite()) return absl::InvalidArgumentError("obstacle_points must be finite");
  }
  if (confirmed_waypoint && (*confirmed_waypoint < 0 || *confirmed_waypoint >= waypoint_count())) {
    return absl::InvalidArgumentError(
        absl::StrFormat("recorded_waypoint %d is not a waypoint of this plan (0..%d)",
                        *confirmed_waypoint, waypoint_count() - 1));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<SessionEvent>> ExecutionSession::Apply(
    const RobotReport& report, std::optional<int> confirmed_waypoint) {
  if (auto st = Check(report, confirmed_waypoint); !st.ok()) return st;
  if (report.position) {
    pose_ = *report.position;
    have_pose_ = true;
  }
  const std::vector<MonitorEvent> events = monitor_.Apply(report);
  if (confirmed_waypoint && !confirmed_[*confirmed_waypoint]) {
    confirmed_[*confirmed_waypoint] = 1;
    ++confirmed_count_;
  }
  std::vector<SessionEvent> out;
  auto add = [&](SessionEvent::Kind kind, const MonitorEvent& e) -> SessionEvent& {
    SessionEvent& s = out.emplace_back();
    s.kind = kind;
    s.waypoint = e.waypoint;
    s.reason = e.reason;
    return s;
  };
  for (const auto& e : events) {
    switch (e.kind) {
      case MonitorEvent::kRecord: {
        Record(e.waypoint);
        SessionEvent& r = add(SessionEvent::kRecord, e);
        r.sensor_position = SensorPosition(e.waypoint);
        r.sensor_orientation = plan_->viewpoints(e.waypoint).orientation();
        if (monitor_.next_waypoint() < waypoint_count()) out.push_back(NextWaypoint());
        break;
      }
      case MonitorEvent::kReplanned:
        FillPath(add(SessionEvent::kReplanned, e));
        break;
      case MonitorEvent::kMoved: {
        SessionEvent& r = add(SessionEvent::kMoved, e);
        r.sensor_position = SensorPosition(e.waypoint);
        r.sensor_orientation = plan_->viewpoints(e.waypoint).orientation();
        break;
      }
      case MonitorEvent::kSkipped: {
        SessionEvent& r = add(SessionEvent::kSkipped, e);
        for (uint32_t t : visibility_->visible(e.waypoint)) {
          if (visibility_->cover_count(t) == ++uncovered_[t] && !recorded_target_[t]) {
            ++r.lost_target_count;
          }
        }
        break;
      }
      case MonitorEvent::kDone:
        done_ = true;
        add(SessionEvent::kDone, e);
        break;
    }
  }
  return out;
}

void ExecutionSession::Record(int waypoint) {
  for (uint32_t t : visibility_->visible(waypoint)) {
    if (!recorded_target_[t]) {
      recorded_target_[t] = true;
      ++recorded_;
    }
  }
}

Eigen::Vector3f ExecutionSession::SensorPosition(int k) const {
  const auto& vp = plan_->viewpoints(k);
  if (!monitor_.moved()[k]) return ToVector3f(vp.position());
  return ToVector3f(vp.position()) + monitor_.route()[monitor_.waypoint_route_index()[k]] -
         ToVector3f(vp.base_position());
}

void ExecutionSession::FillPath(SessionEvent& e) const {
  e.waypoint = monitor_.next_waypoint();
  e.path.clear();
  if (e.waypoint >= waypoint_count()) return;
  const auto& route = monitor_.route();
  const size_t to = monitor_.waypoint_route_index()[e.waypoint];
  if (have_pose_) e.path.push_back(pose_);
  for (size_t i = monitor_.progress_index() + (have_pose_ ? 1 : 0); i <= to && i < route.size();
       ++i) {
    e.path.push_back(route[i]);
  }
  if (e.path.size() == 1 && to < route.size()) e.path.push_back(route[to]);
}

SessionEvent ExecutionSession::NextWaypoint() const {
  SessionEvent e;
  e.kind = SessionEvent::kNextWaypoint;
  FillPath(e);
  return e;
}

SessionProgress ExecutionSession::Progress() const {
  SessionProgress p;
  p.waypoints_done = monitor_.handled_count();
  p.waypoints_total = waypoint_count();
  p.next_waypoint = monitor_.next_waypoint();
  p.distance_left_m = monitor_.distance_left_m();
  p.coverage_recorded =
      visibility_->covered() == 0 ? 0.0 : static_cast<double>(recorded_) / visibility_->covered();
  p.waypoints_confirmed = confirmed_count_;
  return p;
}

int ExecutionSession::recorded_waypoint_count() const {
  return static_cast<int>(std::count(monitor_.skipped().begin(), monitor_.skipped().end(), 0));
}

void ExecutionSession::SaveTo(v1::ExecutionSessionState& st) const {
  SetVec(st.mutable_pose(), pose_);
  st.set_have_pose(have_pose_);
  st.set_done(done_);
  st.clear_recorded_targets();
  for (uint32_t t = 0; t < recorded_target_.size(); ++t) {
    if (recorded_target_[t]) st.add_recorded_targets(t);
  }
  st.clear_confirmed_waypoints();
  for (int k = 0; k < static_cast<int>(confirmed_.size()); ++k) {
    if (confirmed_[k]) st.add_confirmed_waypoints(k);
  }
  *st.mutable_monitor() = monitor_.State();
}

absl::Status ExecutionSession::Restore(const v1::ExecutionSessionState& saved) {
  if (auto st = monitor_.Restore(saved.monitor()); !st.ok()) return st;
  pose_ = ToVector3f(saved.pose());
  have_pose_ = saved.have_pose();
  done_ = saved.done();
  for (uint32_t t : saved.recorded_targets()) {
    if (t < recorded_target_.size() && !recorded_target_[t]) {
      recorded_target_[t] = true;
      ++recorded_;
    }
  }
  for (int k : saved.confirmed_waypoints()) {
    if (k >= 0 && k < static_cast<int>(confirmed_.size()) && !confirmed_[k]) {
      confirmed_[k] = 1;
      ++confirmed_count_;
    }
  }
  for (int k = 0; k < waypoint_count(); ++k) {  // skipped stops cover nothing now
    if (!monitor_.skipped()[k]) continue;
    for (uint32_t t : visibility_->visible(k)) ++uncovered_[t];
  }
  return absl::OkStatus();
}

}  // namespace covplan
