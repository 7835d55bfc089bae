// Builds the narrow-band signed distance field of a mesh that need not be watertight.
//
// 1. Unsigned distance: for every triangle, the exact point-triangle distance (Ericson,
//    "Real-Time Collision Detection", §5.1.5) at each voxel centre within truncation of its
//    bounding box; the minimum over triangles is kept.
// 2. Sign: 6-connected flood fill of free space from the grid border (padded, so always free)
//    and from extra seeds (points above the navmesh, so rooms closed by a roof are reached).
//    Voxels whose centre lies within voxel·√3/2 of a surface block the fill (they are the
//    voxels a surface passes through, a 6-separating set). Reached voxels are positive,
//    blocked voxels next to a reached one are positive, all others negative. Parity counting
//    along rays (the original's voxblox path) needs a watertight mesh; BIM exports are not.
#ifndef COVPLAN_CORE_MODEL_DISTANCE_FIELD_BUILDER_H_
#define COVPLAN_CORE_MODEL_DISTANCE_FIELD_BUILDER_H_

#include <vector>

#include "core/model/distance_field.h"
#include "core/model/triangle_mesh.h"
#include "core/util/context.h"

namespace covplan {

struct DistanceFieldOptions {
  double voxel_m = 0.05;
  double truncation_m = 0.15;
};

DistanceField BuildDistanceField(const TriangleMesh& mesh, const DistanceFieldOptions& options,
                                 const std::vector<Eigen::Vector3f>& free_seeds, Context& ctx);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_DISTANCE_FIELD_BUILDER_H_
