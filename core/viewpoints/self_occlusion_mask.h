// Robot self-occlusion mask (paper §III-C, second check): which directions from the sensor are
// blocked by the robot's own body. Precomputed once per robot: every point of a spherical
// Fibonacci set (directions in the sensor frame) is marked blocked when the ray from the
// sensor origin along it hits a body part (boxes and vertical cylinders of the robot profile,
// base frame). A lookup maps a direction to its nearest mask point in O(1) (Keinert et al.).
// Unlike the original's robot_body_filter mask on a 1 m sphere, body parts at any distance
// count, and a failed mask is an error, not silently all-visible.
#ifndef COVPLAN_CORE_VIEWPOINTS_SELF_OCCLUSION_MASK_H_
#define COVPLAN_CORE_VIEWPOINTS_SELF_OCCLUSION_MASK_H_

#include <vector>

#include "core/viewpoints/fibonacci_sphere.h"
#include "core/viewpoints/sensor_model.h"
#include "covplan/v1/profiles.pb.h"

namespace covplan {

class SelfOcclusionMask {
 public:
  // mount = sensor frame in the base frame.
  SelfOcclusionMask(const v1::RobotProfile& robot, const Pose3& mount, uint32_t points = 20000);

  // Direction in the sensor frame (need not be normalised).
  bool Blocked(const Eigen::Vector3f& direction) const {
    // Bodies sit below most sensors: directions above every blocked mask point (plus one
    // lattice spacing) are free without the lookup.
    if (direction.z() > free_above_z_ * direction.norm()) return false;
    return blocked_[sphere_.Nearest(direction.cast<double>().normalized())] != 0;
  }
  double blocked_fraction() const;
  const FibonacciSphere& sphere() const { return sphere_; }
  bool blocked_point(uint32_t i) const { return blocked_[i] != 0; }

 private:
  FibonacciSphere sphere_;
  std::vector<char> blocked_;
  float free_above_z_ = 1.0f;  // unit-direction z above which nothing is blocked
};

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_SELF_OCCLUSION_MASK_H_
