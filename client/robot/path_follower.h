// PathFollower: a simulated robot's motion along the path the server last sent: straight
// segments at a given step per tick, resuming from the path point nearest to where the robot
// is when a new path arrives. Used by covplan-robot simulate, the tests and the benchmark.
#ifndef COVPLAN_CLIENT_ROBOT_PATH_FOLLOWER_H_
#define COVPLAN_CLIENT_ROBOT_PATH_FOLLOWER_H_

#include <cmath>
#include <vector>

#include "covplan/v1/service.pb.h"

namespace covplan::robot {

class PathFollower {
 public:
  // Takes NEXT_WAYPOINT / REPLANNED paths from the events; ignores the rest.
  void Take(const v1::ExecutionEvent& e) {
    if (e.kind() != v1::ExecutionEvent::NEXT_WAYPOINT &&
        e.kind() != v1::ExecutionEvent::REPLANNED) {
      return;
    }
    path_.assign(e.path().begin(), e.path().end());
    along_ = 0;
    if (!have_pose_ && !path_.empty()) {
      pose_ = path_[0];
      have_pose_ = true;
    }
    double best = 1e30;
    for (size_t i = 0; i < path_.size(); ++i) {
      const double d = std::hypot(path_[i].x() - pose_.x(), path_[i].y() - pose_.y());
      if (d < best) {
        best = d;
        along_ = i;
      }
    }
  }
  // Moves up to step_m along the path.
  void Advance(double step_m) {
    while (step_m > 0 && along_ + 1 < path_.size()) {
      const auto& t = path_[along_ + 1];
      const double dx = t.x() - pose_.x(), dy = t.y() - pose_.y(), dz = t.z() - pose_.z();
      const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (d <= step_m) {
        pose_ = t;
        step_m -= d;
        ++along_;
      } else {
        pose_.set_x(pose_.x() + dx / d * step_m);
        pose_.set_y(pose_.y() + dy / d * step_m);
        pose_.set_z(pose_.z() + dz / d * step_m);
        step_m = 0;
      }
    }
  }
  bool have_pose() const { return have_pose_; }
  const v1::Vec3& pose() const { return pose_; }
  const std::vector<v1::Vec3>& path() const { return path_; }
  size_t along() const { return along_; }

 private:
  std::vector<v1::Vec3> path_;
  size_t along_ = 0;
  v1::Vec3 pose_;
  bool have_pose_ = false;
};

}  // namespace covplan::robot

#endif  // COVPLAN_CLIENT_ROBOT_PATH_FOLLOWER_H_
