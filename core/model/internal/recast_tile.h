// The first Recast stages of one navmesh tile, shared by the navmesh stage (navmesh_builder.cc,
// which goes on to regions and polygons) and the execution stage's tile-cache layers
// (core/execution/obstacle_navmesh.cc, which stores the eroded heightfield as layers):
// the model's triangles in Recast's frame with their walkable areas, then per tile
// rasterise -> filter low obstacles, ledges and low-clearance spans -> compact heightfield ->
// erode by the robot radius (Recast.h documents each stage).
//
// Thread safety: RasterizeTile only reads its input; calls for different tiles may run at once,
// each with its own rcContext.
#ifndef COVPLAN_CORE_MODEL_INTERNAL_RECAST_TILE_H_
#define COVPLAN_CORE_MODEL_INTERNAL_RECAST_TILE_H_

#include <Recast.h>

#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "core/model/navmesh_builder.h"
#include "core/model/triangle_mesh.h"
#include "core/util/context.h"

namespace covplan::internal {

// Forwards Recast's own errors into our context; everything else is dropped.
class RecastLog : public rcContext {
 public:
  explicit RecastLog(Context& ctx) : rcContext(true), ctx_(ctx) {}

 protected:
  void doLog(rcLogCategory category, const char* msg, int length) override;

 private:
  Context& ctx_;
};

// The model's triangles in Recast's frame (p_rc = (x, z, -y), navmesh.h), the walkable area of
// each (from its slope, options.never_walkable and options.double_sided_floors), and each
// triangle's x-z bounds (min x, min z, max x, max z) for picking a tile's triangles.
struct RecastInput {
  std::vector<float> verts;
  std::vector<int> tris;
  std::vector<unsigned char> areas;
  std::vector<float> tri_bounds;
  float bmin[3] = {0, 0, 0};
  float bmax[3] = {0, 0, 0};
};
RecastInput MakeRecastInput(const TriangleMesh& mesh, const NavMeshOptions& options);

// Recast's configuration for the robot and cell sizes of `options`, tiles of tile_cells cells,
// over the input's bounds.
rcConfig MakeRecastConfig(const NavMeshOptions& options, const RecastInput& input, int tile_cells);

struct CompactHeightfieldDeleter {
  void operator()(rcCompactHeightfield* chf) const { rcFreeCompactHeightfield(chf); }
};
using CompactHeightfieldPtr = std::unique_ptr<rcCompactHeightfield, CompactHeightfieldDeleter>;

// One tile's eroded compact heightfield. `tile_cfg` is `base` moved onto tile (tx, ty) with its
// border (width, height and bounds include borderSize cells on each side); tile_bmin/tile_bmax
// are the tile's exact bounds without the border. A null heightfield when no triangle touches
// the tile.
absl::Status RasterizeTile(rcContext& rc, const rcConfig& base, int tx, int ty,
                           const RecastInput& input, rcConfig& tile_cfg, float tile_bmin[3],
                           float tile_bmax[3], CompactHeightfieldPtr& out);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_RECAST_TILE_H_
