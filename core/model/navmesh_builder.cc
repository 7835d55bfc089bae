#include "core/model/navmesh_builder.h"

#include <DetourNavMesh.h>
#include <DetourNavMeshBuilder.h>
#include <Recast.h>

#include <cmath>
#include <cstring>

#include "absl/strings/str_format.h"
#include "core/model/internal/recast_tile.h"
#include "core/util/stages.h"

namespace covplan {
namespace {

struct Heap {
  internal::CompactHeightfieldPtr chf;
  rcContourSet* cset = nullptr;
  rcPolyMesh* pmesh = nullptr;
  rcPolyMeshDetail* dmesh = nullptr;
  ~Heap() {
    rcFreeContourSet(cset);
    rcFreePolyMesh(pmesh);
    rcFreePolyMeshDetail(dmesh);
  }
};

// One tile; returns an empty string when the tile has no walkable polygon.
absl::StatusOr<std::string> BuildTile(internal::RecastLog& rc, const rcConfig& base_cfg, int tx,
                                      int ty, const internal::RecastInput& input,
                                      const NavMeshOptions& o) {
  rcConfig cfg;
  float tile_bmin[3], tile_bmax[3];
  Heap h;
  if (auto s =
          internal::RasterizeTile(rc, base_cfg, tx, ty, input, cfg, tile_bmin, tile_bmax, h.chf);
      !s.ok()) {
    return s;
  }
  if (!h.chf) return std::string();
  if (!rcBuildDistanceField(&rc, *h.chf) ||
      !rcBuildRegions(&rc, *h.chf, cfg.borderSize, cfg.minRegionArea, cfg.mergeRegionArea)) {
    return absl::InternalError("recast: region building failed");
  }
  h.cset = rcAllocContourSet();
  if (!rcBuildContours(&rc, *h.chf, cfg.maxSimplificationError, cfg.maxEdgeLen, *h.cset)) {
    return absl::InternalError("recast: contour building failed");
  }
  if (h.cset->nconts == 0) return std::string();
  h.pmesh = rcAllocPolyMesh();
  if (!rcBuildPolyMesh(&rc, *h.cset, cfg.maxVertsPerPoly, *h.pmesh)) {
    return absl::InternalError("recast: polygon mesh building failed");
  }
  h.dmesh = rcAllocPolyMeshDetail();
  if (!rcBuildPolyMeshDetail(&rc, *h.pmesh, *h.chf, cfg.detailSampleDist, cfg.detailSampleMaxError,
                             *h.dmesh)) {
    return absl::InternalError("recast: detail mesh building failed");
  }
  if (h.pmesh->npolys == 0) return std::string();
  for (int i = 0; i < h.pmesh->npolys; ++i) {
    h.pmesh->flags[i] = h.pmesh->areas[i] == RC_WALKABLE_AREA ? kNavWalkableFlag : 0;
  }

  dtNavMeshCreateParams p{};
  p.verts = h.pmesh->verts;
  p.vertCount = h.pmesh->nverts;
  p.polys = h.pmesh->polys;
  p.polyAreas = h.pmesh->areas;
  p.polyFlags = h.pmesh->flags;
  p.polyCount = h.pmesh->npolys;
  p.nvp = h.pmesh->nvp;
  p.detailMeshes = h.dmesh->meshes;
  p.detailVerts = h.dmesh->verts;
  p.detailVertsCount = h.dmesh->nverts;
  p.detailTris = h.dmesh->tris;
  p.detailTriCount = h.dmesh->ntris;
  p.walkableHeight = static_cast<float>(o.agent.height_m);
  p.walkableRadius = static_cast<float>(o.agent.radius_m);
  p.walkableClimb = static_cast<float>(o.agent.max_step_m);
  p.tileX = tx;
  p.tileY = ty;
  p.tileLayer = 0;
  std::memcpy(p.bmin, h.pmesh->bmin, sizeof(p.bmin));
  std::memcpy(p.bmax, h.pmesh->bmax, sizeof(p.bmax));
  // Keep the tile bounds exact so neighbouring tiles link.
  p.bmin[0] = tile_bmin[0];
  p.bmin[2] = tile_bmin[2];
  p.bmax[0] = tile_bmax[0];
  p.bmax[2] = tile_bmax[2];
  p.cs = cfg.cs;
  p.ch = cfg.ch;
  p.buildBvTree = true;
  unsigned char* data = nullptr;
  int size = 0;
  if (!dtCreateNavMeshData(&p, &data, &size)) {
    return absl::InternalError(
        absl::StrFormat("detour: cannot create tile (%d,%d) data (%d vertices, %d polygons)", tx,
                        ty, h.pmesh->nverts, h.pmesh->npolys));
  }
  std::string blob(reinterpret_cast<char*>(data), static_cast<size_t>(size));
  dtFree(data);
  return blob;
}

}  // namespace

absl::StatusOr<std::unique_ptr<NavMesh>> BuildNavMesh(const TriangleMesh& mesh,
                                                      const NavMeshOptions& o, Context& ctx) {
  const NavAgent& a = o.agent;
  if (!(a.radius_m >= 0 && a.height_m > 0 && a.max_step_m >= 0 && a.max_slope_deg > 0 &&
        a.max_slope_deg < 90 && o.cell_m > 0 && o.cell_height_m > 0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "bad robot navigation profile: radius %.2f m, height %.2f m, step %.2f m, slope %.1f "
        "deg, cell %.3f m (need radius >= 0, height > 0, 0 < slope < 90)",
        a.radius_m, a.height_m, a.max_step_m, a.max_slope_deg, o.cell_m));
  }
  const internal::RecastInput input = internal::MakeRecastInput(mesh, o);
  const rcConfig cfg = internal::MakeRecastConfig(o, input, o.tile_cells);
  const float* bmin = input.bmin;
  const float* bmax = input.bmax;
  const float tile_m = cfg.tileSize * cfg.cs;
  const int tiles_x = static_cast<int>(std::ceil((bmax[0] - bmin[0]) / tile_m));
  const int tiles_y = static_cast<int>(std::ceil((bmax[2] - bmin[2]) / tile_m));
  internal::RecastLog rc(ctx);
  std::vector<std::string> tiles;
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < tiles_x; ++tx) {
      if (ctx.cancelled()) return ctx.CheckCancelled(stages::kNavmesh);
      auto tile = BuildTile(rc, cfg, tx, ty, input, o);
      if (!tile.ok()) return tile.status();
      if (!tile->empty()) tiles.push_back(std::move(*tile));
      ctx.Progress(stages::kNavmesh, static_cast<uint64_t>(ty * tiles_x + tx + 1),
                   static_cast<uint64_t>(tiles_x * tiles_y), "tiles");
    }
  }
  return NavMesh::FromTiles(a, bmin, tile_m, std::move(tiles));
}

}  // namespace covplan
