// The occupancy map (paper §III-A, OctoMap, 0.075 m): every voxel a triangle passes through
// is occupied, found by direct voxelisation (exact triangle-box overlap over each triangle's
// bounding box), not by inserting millions of sensor rays from one corner as the original did.
// Unknown space stays unknown (treated as free by the occlusion checker, as in the paper).
#ifndef COVPLAN_CORE_MODEL_OCCUPANCY_BUILDER_H_
#define COVPLAN_CORE_MODEL_OCCUPANCY_BUILDER_H_

#include <memory>

#include "core/model/triangle_mesh.h"
#include "core/util/context.h"

namespace octomap {
class OcTree;
}

namespace covplan {

// occupied_voxels (optional) receives the number of occupied voxels at full resolution; the
// returned tree is pruned (eight occupied children become one node).
std::unique_ptr<octomap::OcTree> BuildOccupancy(const TriangleMesh& mesh, double resolution_m,
                                                Context& ctx, size_t* occupied_voxels = nullptr);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_OCCUPANCY_BUILDER_H_
