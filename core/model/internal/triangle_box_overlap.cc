#include "core/model/internal/triangle_box_overlap.h"

#include <algorithm>
#include <cmath>

namespace covplan::internal {
namespace {

// True if `axis` separates the triangle (vertices relative to the box centre) from the box.
bool Separates(const Eigen::Vector3d& axis, const Eigen::Vector3d& v0, const Eigen::Vector3d& v1,
               const Eigen::Vector3d& v2, const Eigen::Vector3d& h) {
  const double p0 = axis.dot(v0), p1 = axis.dot(v1), p2 = axis.dot(v2);
  const double r =
      h.x() * std::abs(axis.x()) + h.y() * std::abs(axis.y()) + h.z() * std::abs(axis.z());
  return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
}

}  // namespace

bool TriangleBoxOverlap(const Eigen::Vector3d& box_center, const Eigen::Vector3d& h,
                        const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c) {
  const Eigen::Vector3d v0 = a - box_center, v1 = b - box_center, v2 = c - box_center;
  // Box face normals: the triangle's bounds against the box.
  for (int i = 0; i < 3; ++i) {
    if (std::min({v0[i], v1[i], v2[i]}) > h[i] || std::max({v0[i], v1[i], v2[i]}) < -h[i]) {
      return false;
    }
  }
  const Eigen::Vector3d e[3] = {v1 - v0, v2 - v1, v0 - v2};
  // Triangle plane.
  if (Separates(e[0].cross(e[1]), v0, v1, v2, h)) return false;
  // Edge x box-axis cross products.
  for (const auto& edge : e) {
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d axis = edge.cross(Eigen::Vector3d::Unit(i));
      if (axis.squaredNorm() < 1e-24) continue;
      if (Separates(axis, v0, v1, v2, h)) return false;
    }
  }
  return true;
}

}  // namespace covplan::internal
