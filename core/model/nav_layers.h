// NavLayers: the walkable floor of a model for one robot as Detour tile-cache layers
// (DetourTileCacheBuilder: one layer per storey of each tile), the input of the execution
// stage's obstacle navmesh (core/execution/obstacle_navmesh.h). Built by the model stage from
// the same triangles and Recast stages as the navmesh (core/model/internal/recast_tile.h:
// rasterise, filter, compact, erode by the robot radius) and stored in the bundle, so that
// navigation-only floors (IfcSpace floors) and never-walkable triangles count the same.
//
// Thread safety: immutable once built; may be shared by any number of threads.
#ifndef COVPLAN_CORE_MODEL_NAV_LAYERS_H_
#define COVPLAN_CORE_MODEL_NAV_LAYERS_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/navmesh.h"
#include "core/model/navmesh_builder.h"
#include "core/model/triangle_mesh.h"
#include "core/util/context.h"

namespace covplan {

class NavLayers {
 public:
  // Tiles of tile_cells x tile_cells cells (at most 255, Detour's layer limit): smaller tiles
  // rebuild faster when an obstacle touches them.
  static absl::StatusOr<std::shared_ptr<const NavLayers>> Build(const TriangleMesh& mesh,
                                                                const NavMeshOptions& options,
                                                                Context& ctx, int tile_cells = 64);

  std::string Serialize() const;
  static absl::StatusOr<std::shared_ptr<const NavLayers>> Deserialize(const std::string& bytes);

  const NavAgent& agent() const { return agent_; }
  const float* origin_rc() const { return origin_rc_; }
  float cell_m() const { return cell_m_; }
  float cell_height_m() const { return cell_height_m_; }
  int tile_cells() const { return tile_cells_; }
  const std::vector<std::string>& layers() const { return layers_; }
  size_t layer_count() const { return layers_.size(); }
  size_t bytes() const;

 private:
  NavAgent agent_;
  float origin_rc_[3] = {0, 0, 0};
  float cell_m_ = 0, cell_height_m_ = 0;
  int tile_cells_ = 0;
  std::vector<std::string> layers_;  // dtBuildTileCacheLayer blobs (uncompressed)
};

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_NAV_LAYERS_H_
