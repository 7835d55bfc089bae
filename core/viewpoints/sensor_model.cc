#include "core/viewpoints/sensor_model.h"

namespace covplan {

Eigen::Quaternionf RotationFromRpyDeg(double roll_deg, double pitch_deg, double yaw_deg) {
  const double k = M_PI / 180.0;
  return (Eigen::AngleAxisd(yaw_deg * k, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch_deg * k, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_deg * k, Eigen::Vector3d::UnitX()))
      .cast<float>()
      .normalized();
}

}  // namespace covplan
