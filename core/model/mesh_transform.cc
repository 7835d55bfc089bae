#include "core/model/mesh_transform.h"

#include <cmath>

#include "core/model/mesh_loader.h"

namespace covplan {

Eigen::Affine3d MeshTransform::Matrix(const std::string& path) const {
  const bool y_up = up_axis == UpAxis::kY || (up_axis == UpAxis::kAuto && FormatIsYUp(path));
  Eigen::Matrix3d up = Eigen::Matrix3d::Identity();
  if (y_up) up << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // (x, y, z) -> (x, -z, y)
  const Eigen::Vector3d r = rotation_deg * (M_PI / 180.0);
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  Eigen::Affine3d m = Eigen::Affine3d::Identity();
  m.linear() = rotation * (scale * up);
  m.translation() = translation_m;
  return m;
}

bool MeshTransform::IsIdentityFor(const std::string& path) const {
  return Matrix(path).matrix().isIdentity(0.0);
}

void ApplyTransform(const Eigen::Affine3d& transform, TriangleMesh& mesh) {
  if (transform.matrix().isIdentity(0.0)) return;
  for (auto& v : mesh.vertices) v = (transform * v.cast<double>()).cast<float>();
  // A mirroring transform (negative scale) would flip every winding; restore it so normals keep
  // pointing the way the author meant.
  if (transform.linear().determinant() < 0) {
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  }
}

}  // namespace covplan
