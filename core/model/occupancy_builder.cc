#include "core/model/occupancy_builder.h"

#include <octomap/OcTree.h>

#include <unordered_set>

#include "core/model/internal/triangle_box_overlap.h"

namespace covplan {

std::unique_ptr<octomap::OcTree> BuildOccupancy(const TriangleMesh& mesh, double resolution_m,
                                                Context& ctx, size_t* occupied_voxels) {
  auto tree = std::make_unique<octomap::OcTree>(resolution_m);
  const float occupied = tree->getClampingThresMaxLog();
  // Surfaces lying exactly on voxel faces (floors at z = 0) mark the voxels on both sides: a
  // small slack makes that independent of float rounding in keyToCoord.
  const double slack = 1e-4 * resolution_m;
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * resolution_m + slack);
  octomap::KeySet keys;
  const size_t n = mesh.triangles.size();
  for (size_t t = 0; t < n; ++t) {
    const Eigen::Vector3d a = mesh.corner(t, 0).cast<double>();
    const Eigen::Vector3d b = mesh.corner(t, 1).cast<double>();
    const Eigen::Vector3d c = mesh.corner(t, 2).cast<double>();
    const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(c) - Eigen::Vector3d::Constant(slack);
    const Eigen::Vector3d hi = a.cwiseMax(b).cwiseMax(c) + Eigen::Vector3d::Constant(slack);
    octomap::OcTreeKey k0, k1;
    if (!tree->coordToKeyChecked(lo.x(), lo.y(), lo.z(), k0) ||
        !tree->coordToKeyChecked(hi.x(), hi.y(), hi.z(), k1)) {
      continue;  // outside OctoMap's ±(2^15 · resolution) range; validation bounds the extent
    }
    octomap::OcTreeKey k;
    for (k[0] = k0[0]; k[0] <= k1[0]; ++k[0]) {
      for (k[1] = k0[1]; k[1] <= k1[1]; ++k[1]) {
        for (k[2] = k0[2]; k[2] <= k1[2]; ++k[2]) {
          const octomap::point3d p = tree->keyToCoord(k);
          if (internal::TriangleBoxOverlap(Eigen::Vector3d(p.x(), p.y(), p.z()), half, a, b, c)) {
            keys.insert(k);
          }
        }
      }
    }
    if ((t & 4095) == 0) ctx.Progress("occupancy", static_cast<double>(t) / n);
  }
  for (const auto& key : keys) tree->setNodeValue(key, occupied, /*lazy_eval=*/true);
  tree->updateInnerOccupancy();
  tree->prune();
  if (occupied_voxels != nullptr) *occupied_voxels = keys.size();
  return tree;
}

}  // namespace covplan
