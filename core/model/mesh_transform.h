// The import transform (scale, rotation, translation, up axis), applied once to the mesh so
// every later stage works in the model frame: p' = T + R * (s * U * p), where U maps a Y-up
// file to Z up ((x, y, z) -> (x, -z, y), the inverse of assimp's IFC rotation), and
// R = Rz * Ry * Rx from rotation_deg.
#ifndef COVPLAN_CORE_MODEL_MESH_TRANSFORM_H_
#define COVPLAN_CORE_MODEL_MESH_TRANSFORM_H_

#include <Eigen/Geometry>
#include <string>

#include "core/model/triangle_mesh.h"

namespace covplan {

enum class UpAxis { kAuto, kZ, kY };

struct MeshTransform {
  double scale = 1.0;
  Eigen::Vector3d rotation_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d translation_m = Eigen::Vector3d::Zero();
  UpAxis up_axis = UpAxis::kAuto;

  // The affine map for a file at `path` (kAuto resolves by format, see FormatIsYUp).
  Eigen::Affine3d Matrix(const std::string& path) const;
  bool IsIdentityFor(const std::string& path) const;
};

void ApplyTransform(const Eigen::Affine3d& transform, TriangleMesh& mesh);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_MESH_TRANSFORM_H_
