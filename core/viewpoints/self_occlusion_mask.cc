#include "core/viewpoints/self_occlusion_mask.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace covplan {
namespace {

using Eigen::Vector3d;

Vector3d V(const v1::Vec3& v) { return {v.x(), v.y(), v.z()}; }

// Ray o + t·d (t > 0) against an axis-aligned box: slab test.
bool HitsBox(const Vector3d& o, const Vector3d& d, const Vector3d& lo, const Vector3d& hi) {
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return t1 > 1e-9;
}

// Ray against a vertical (z-axis) capped cylinder.
bool HitsCylinder(const Vector3d& o, const Vector3d& d, const Vector3d& center, double radius,
                  double height) {
  const double z0 = center.z() - height / 2, z1 = center.z() + height / 2;
  const double ox = o.x() - center.x(), oy = o.y() - center.y();
  auto inside_z = [&](double t) {
    const double z = o.z() + t * d.z();
    return t > 1e-9 && z >= z0 && z <= z1;
  };
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-12) {  // the side
    const double b = 2 * (ox * d.x() + oy * d.y()), c = ox * ox + oy * oy - radius * radius;
    const double disc = b * b - 4 * a * c;
    if (disc >= 0) {
      const double s = std::sqrt(disc);
      if (inside_z((-b - s) / (2 * a)) || inside_z((-b + s) / (2 * a))) return true;
    }
  }
  if (std::abs(d.z()) > 1e-12) {  // the caps
    for (double z : {z0, z1}) {
      const double t = (z - o.z()) / d.z();
      const double x = ox + t * d.x(), y = oy + t * d.y();
      if (t > 1e-9 && x * x + y * y <= radius * radius) return true;
    }
  }
  return false;
}

}  // namespace

SelfOcclusionMask::SelfOcclusionMask(const v1::RobotProfile& robot, const Pose3& mount,
                                     uint32_t points)
    : sphere_(points), blocked_(points, 0) {
  const Vector3d origin = mount.position.cast<double>();
  const Eigen::Matrix3d r = mount.rotation.toRotationMatrix().cast<double>();
  for (uint32_t i = 0; i < points; ++i) {
    const Vector3d d = r * sphere_.Point(i);  // base frame
    for (const auto& part : robot.body()) {
      bool hit = false;
      if (part.has_box()) {
        const Vector3d c = V(part.box().center_m()), h = V(part.box().size_m()) / 2;
        hit = HitsBox(origin, d, c - h, c + h);
      } else if (part.has_cylinder()) {
        hit = HitsCylinder(origin, d, V(part.cylinder().center_m()), part.cylinder().radius_m(),
                           part.cylinder().height_m());
      }
      if (hit) {
        blocked_[i] = 1;
        break;
      }
    }
  }
  // Highest blocked direction, plus two lattice spacings (~sqrt(4π/n) rad each) of margin so
  // the nearest-point lookup of a direction just above it is still taken.
  double max_z = -1.0;
  for (uint32_t i = 0; i < points; ++i) {
    if (blocked_[i]) max_z = std::max(max_z, sphere_.Point(i).z());
  }
  const double margin = 2.0 * std::sqrt(4.0 * M_PI / points);
  bool any = false;
  for (char b : blocked_) any |= b != 0;
  // With nothing blocked every direction is free (-2: below any unit z).
  free_above_z_ = any ? static_cast<float>(std::min(1.0, max_z + margin)) : -2.0f;
}

double SelfOcclusionMask::blocked_fraction() const {
  return static_cast<double>(std::count(blocked_.begin(), blocked_.end(), 1)) / blocked_.size();
}

}  // namespace covplan
