// The sensor's field of view and range (paper §III-C, first check) and sensor poses.
//
// Sensor frame: x forward, y left, z up. A direction's azimuth is atan2(y, x), measured from
// +x (the horizontal FOV is centred on it); its elevation is atan2(z, hypot(x, y)), measured
// from the x-y plane. Both are true angles; the original implementation compared asin(y/r)
// against the limits and used |min| + |max| as the width, which is wrong for limited FOVs.
#ifndef COVPLAN_CORE_VIEWPOINTS_SENSOR_MODEL_H_
#define COVPLAN_CORE_VIEWPOINTS_SENSOR_MODEL_H_

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace covplan {

struct SensorModel {
  double horizontal_fov_deg = 360.0;
  double vertical_min_deg = -60.0;
  double vertical_max_deg = 60.0;
  double min_range_m = 0.45;
  double max_range_m = 10.0;

  // `d` is the target in the sensor frame (not normalised).
  bool Contains(const Eigen::Vector3f& d) const {
    const float r2 = d.squaredNorm();
    if (r2 < min_range_m * min_range_m || r2 > max_range_m * max_range_m) return false;
    const float elevation_deg = std::atan2(d.z(), std::hypot(d.x(), d.y())) * kDeg;
    if (elevation_deg < vertical_min_deg || elevation_deg > vertical_max_deg) return false;
    if (horizontal_fov_deg >= 360.0) return true;
    return std::abs(std::atan2(d.y(), d.x()) * kDeg) <= 0.5 * horizontal_fov_deg;
  }

  static constexpr float kDeg = static_cast<float>(180.0 / M_PI);
};

// The same test with the trigonometry done once: elevation limits become slopes z / hypot(x, y)
// compared without atan2 (the hot loop of the reward stage runs it 10^7-10^8 times).
class FovTest {
 public:
  explicit FovTest(const SensorModel& s)
      : min_r2_(static_cast<float>(s.min_range_m * s.min_range_m)),
        max_r2_(static_cast<float>(s.max_range_m * s.max_range_m)),
        tan_min_(Slope(s.vertical_min_deg)),
        tan_max_(Slope(s.vertical_max_deg)),
        full_circle_(s.horizontal_fov_deg >= 360.0),
        half_fov_deg_(static_cast<float>(0.5 * s.horizontal_fov_deg)) {}

  bool operator()(const Eigen::Vector3f& d) const {
    const float r2 = d.squaredNorm();
    if (r2 < min_r2_ || r2 > max_r2_) return false;
    const float h = std::sqrt(d.x() * d.x() + d.y() * d.y());
    if (d.z() < tan_min_ * h || d.z() > tan_max_ * h) {
      // Straight up or down (h = 0) only passes a band that reaches ±90°.
      if (!(h == 0 && ((d.z() > 0 && tan_max_ == kInf) || (d.z() < 0 && tan_min_ == -kInf)))) {
        return false;
      }
    }
    if (full_circle_) return true;
    return std::abs(std::atan2(d.y(), d.x()) * SensorModel::kDeg) <= half_fov_deg_;
  }

 private:
  static constexpr float kInf = std::numeric_limits<float>::infinity();
  static float Slope(double deg) {
    if (deg >= 90.0) return kInf;
    if (deg <= -90.0) return -kInf;
    return static_cast<float>(std::tan(deg * M_PI / 180.0));
  }
  float min_r2_, max_r2_, tan_min_, tan_max_;
  bool full_circle_;
  float half_fov_deg_;
};

// A rigid pose: world = rotation * local + position.
struct Pose3 {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Quaternionf rotation = Eigen::Quaternionf::Identity();

  Eigen::Vector3f ToWorld(const Eigen::Vector3f& local) const {
    return rotation * local + position;
  }
  Eigen::Vector3f ToLocal(const Eigen::Vector3f& world) const {
    return rotation.conjugate() * (world - position);
  }
  Pose3 operator*(const Pose3& child) const {
    return {ToWorld(child.position), (rotation * child.rotation).normalized()};
  }
  Pose3 Inverse() const {
    const Eigen::Quaternionf inv = rotation.conjugate();
    return {-(inv * position), inv};
  }
};

// Rz(yaw) * Ry(pitch) * Rx(roll), angles in degrees.
Eigen::Quaternionf RotationFromRpyDeg(double roll_deg, double pitch_deg, double yaw_deg);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_SENSOR_MODEL_H_
