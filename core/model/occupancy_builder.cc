#include "core/model/occupancy_builder.h"

#include <octomap/OcTree.h>

#include <algorithm>

#include "core/model/internal/triangle_box_overlap.h"
#include "core/util/parallel_for.h"
#include "core/util/stages.h"

namespace covplan {
namespace {

uint64_t Pack(const octomap::OcTreeKey& k) {
  // z major, then y, then x: inserting in this order walks the tree mostly in order.
  return (uint64_t{k[2]} << 32) | (uint64_t{k[1]} << 16) | k[0];
}

octomap::OcTreeKey Unpack(uint64_t p) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(p & 0xFFFF),
                            static_cast<octomap::key_type>((p >> 16) & 0xFFFF),
                            static_cast<octomap::key_type>(p >> 32));
}

}  // namespace

std::unique_ptr<octomap::OcTree> BuildOccupancy(const TriangleMesh& mesh, double resolution_m,
                                                Context& ctx, size_t* occupied_voxels) {
  auto tree = std::make_unique<octomap::OcTree>(resolution_m);
  const float occupied = tree->getClampingThresMaxLog();
  // A surface lying exactly on voxel faces (a floor at z = 0) must occupy the voxel behind it
  // (inside the slab), not the one in front: a ray cast toward a floor target must end in the
  // target's own voxel, not in the air voxel above it. So each triangle is tested shifted by a
  // tiny step against its normal, which also makes the choice independent of float rounding.
  const double slack = 1e-4 * resolution_m;
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * resolution_m);
  const size_t n = mesh.triangles.size();
  // Voxelise triangles in parallel chunks (fixed chunking: the key set does not depend on the
  // thread count), then sort and deduplicate the keys.
  constexpr size_t kChunk = 256;
  const size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<uint64_t>> per_chunk(chunks);
  const octomap::OcTree& t_const = *tree;
  ParallelFor(size_t{0}, chunks, [&](size_t c) {
    std::vector<uint64_t>& keys = per_chunk[c];
    for (size_t t = c * kChunk; t < std::min(n, (c + 1) * kChunk); ++t) {
      const Eigen::Vector3d back = -slack * mesh.area_normal(t).cast<double>().normalized();
      const Eigen::Vector3d a = mesh.corner(t, 0).cast<double>() + back;
      const Eigen::Vector3d b = mesh.corner(t, 1).cast<double>() + back;
      const Eigen::Vector3d cc = mesh.corner(t, 2).cast<double>() + back;
      const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(cc) - Eigen::Vector3d::Constant(slack);
      const Eigen::Vector3d hi = a.cwiseMax(b).cwiseMax(cc) + Eigen::Vector3d::Constant(slack);
      octomap::OcTreeKey k0, k1;
      if (!t_const.coordToKeyChecked(lo.x(), lo.y(), lo.z(), k0) ||
          !t_const.coordToKeyChecked(hi.x(), hi.y(), hi.z(), k1)) {
        continue;  // outside OctoMap's ±(2^15 · resolution) range; validation bounds the extent
      }
      for (unsigned z = k0[2]; z <= k1[2]; ++z) {
        for (unsigned y = k0[1]; y <= k1[1]; ++y) {
          for (unsigned x = k0[0]; x <= k1[0]; ++x) {
            const octomap::OcTreeKey k(x, y, z);
            const octomap::point3d p = t_const.keyToCoord(k);
            if (internal::TriangleBoxOverlap(Eigen::Vector3d(p.x(), p.y(), p.z()), half, a, b,
                                             cc)) {
              keys.push_back(Pack(k));
            }
          }
        }
      }
    }
  });
  ctx.Progress(stages::kOccupancy, 0.4);
  size_t total = 0;
  for (const auto& k : per_chunk) total += k.size();
  std::vector<uint64_t> keys;
  keys.reserve(total);
  for (auto& k : per_chunk) {
    keys.insert(keys.end(), k.begin(), k.end());
    std::vector<uint64_t>().swap(k);
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  ctx.Progress(stages::kOccupancy, 0.6);
  for (uint64_t p : keys) tree->setNodeValue(Unpack(p), occupied, /*lazy_eval=*/true);
  tree->updateInnerOccupancy();
  tree->prune();
  if (occupied_voxels != nullptr) *occupied_voxels = keys.size();
  return tree;
}

}  // namespace covplan
