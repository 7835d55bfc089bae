// Builds the tiled Recast/Detour navmesh of the complete model for one robot profile.
// The Recast pipeline per tile (Recast's own stages, see Recast.h): mark walkable triangles
// (slope) -> rasterise -> filter low obstacles, ledges and low-clearance spans -> compact
// heightfield -> erode by the robot radius -> distance field -> regions -> contours ->
// polygon mesh -> detail mesh -> Detour tile.
#ifndef COVPLAN_CORE_MODEL_NAVMESH_BUILDER_H_
#define COVPLAN_CORE_MODEL_NAVMESH_BUILDER_H_

#include <memory>

#include <vector>

#include "absl/status/statusor.h"
#include "core/model/navmesh.h"
#include "core/model/triangle_mesh.h"
#include "core/util/context.h"

namespace covplan {

struct NavMeshOptions {
  NavAgent agent;
  double cell_m = 0.05;
  double cell_height_m = 0.02;
  int tile_cells = 256;
  // Treat downward-wound near-horizontal triangles as floors too (for exports that wind
  // floors the wrong way); off by default, since it also turns ceilings into floors.
  bool double_sided_floors = false;
  // Per triangle of the input mesh (empty: none): never walkable, however it faces (the top of
  // a suspended ceiling); still solid for headroom and clearance.
  std::vector<char> never_walkable;
};

absl::StatusOr<std::unique_ptr<NavMesh>> BuildNavMesh(const TriangleMesh& mesh,
                                                      const NavMeshOptions& options, Context& ctx);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_NAVMESH_BUILDER_H_
