#include "core/model/navmesh_builder.h"

#include <DetourNavMesh.h>
#include <DetourNavMeshBuilder.h>
#include <Recast.h>

#include <cmath>
#include <cstring>

#include "absl/strings/str_format.h"

namespace covplan {
namespace {

// Forwards Recast's own errors into our context; everything else is dropped.
class RecastLog : public rcContext {
 public:
  explicit RecastLog(Context& ctx) : rcContext(true), ctx_(ctx) {}

 protected:
  void doLog(const rcLogCategory category, const char* msg, const int) override {
    if (category == RC_LOG_ERROR) ctx_.Log(LogLevel::kWarning, std::string("recast: ") + msg);
  }

 private:
  Context& ctx_;
};

struct Heap {
  rcHeightfield* hf = nullptr;
  rcCompactHeightfield* chf = nullptr;
  rcContourSet* cset = nullptr;
  rcPolyMesh* pmesh = nullptr;
  rcPolyMeshDetail* dmesh = nullptr;
  ~Heap() {
    rcFreeHeightField(hf);
    rcFreeCompactHeightfield(chf);
    rcFreeContourSet(cset);
    rcFreePolyMesh(pmesh);
    rcFreePolyMeshDetail(dmesh);
  }
};

// One tile; returns an empty string when the tile has no walkable polygon.
absl::StatusOr<std::string> BuildTile(RecastLog& rc, const rcConfig& base_cfg, int tx, int ty,
                                      const float* bmin_all, const std::vector<float>& verts,
                                      const std::vector<int>& tris,
                                      const std::vector<unsigned char>& areas,
                                      const std::vector<float>& tri_bounds,
                                      const NavMeshOptions& o) {
  rcConfig cfg = base_cfg;
  const float tile_m = cfg.tileSize * cfg.cs;
  cfg.bmin[0] = bmin_all[0] + tx * tile_m;
  cfg.bmin[2] = bmin_all[2] + ty * tile_m;
  cfg.bmax[0] = cfg.bmin[0] + tile_m;
  cfg.bmax[2] = cfg.bmin[2] + tile_m;
  const float tile_bmin[3] = {cfg.bmin[0], cfg.bmin[1], cfg.bmin[2]};
  const float tile_bmax[3] = {cfg.bmax[0], cfg.bmax[1], cfg.bmax[2]};
  cfg.bmin[0] -= cfg.borderSize * cfg.cs;
  cfg.bmin[2] -= cfg.borderSize * cfg.cs;
  cfg.bmax[0] += cfg.borderSize * cfg.cs;
  cfg.bmax[2] += cfg.borderSize * cfg.cs;
  cfg.width = cfg.tileSize + cfg.borderSize * 2;
  cfg.height = cfg.tileSize + cfg.borderSize * 2;

  // Triangles whose bounds touch the bordered tile.
  std::vector<int> local_tris;
  std::vector<unsigned char> local_areas;
  const size_t nt = tris.size() / 3;
  for (size_t t = 0; t < nt; ++t) {
    const float* b = &tri_bounds[t * 4];  // min x, min z, max x, max z (Recast frame)
    if (b[2] < cfg.bmin[0] || b[0] > cfg.bmax[0] || b[3] < cfg.bmin[2] || b[1] > cfg.bmax[2]) {
      continue;
    }
    local_tris.insert(local_tris.end(), &tris[t * 3], &tris[t * 3] + 3);
    local_areas.push_back(areas[t]);
  }
  if (local_tris.empty()) return std::string();

  Heap h;
  h.hf = rcAllocHeightfield();
  if (!rcCreateHeightfield(&rc, *h.hf, cfg.width, cfg.height, cfg.bmin, cfg.bmax, cfg.cs, cfg.ch)) {
    return absl::ResourceExhaustedError("recast: cannot allocate a heightfield tile");
  }
  if (!rcRasterizeTriangles(&rc, verts.data(), static_cast<int>(verts.size() / 3),
                            local_tris.data(), local_areas.data(),
                            static_cast<int>(local_areas.size()), *h.hf, cfg.walkableClimb)) {
    return absl::InternalError("recast: rasterisation failed");
  }
  rcFilterLowHangingWalkableObstacles(&rc, cfg.walkableClimb, *h.hf);
  rcFilterLedgeSpans(&rc, cfg.walkableHeight, cfg.walkableClimb, *h.hf);
  rcFilterWalkableLowHeightSpans(&rc, cfg.walkableHeight, *h.hf);
  h.chf = rcAllocCompactHeightfield();
  if (!rcBuildCompactHeightfield(&rc, cfg.walkableHeight, cfg.walkableClimb, *h.hf, *h.chf)) {
    return absl::ResourceExhaustedError("recast: cannot build the compact heightfield");
  }
  if (!rcErodeWalkableArea(&rc, cfg.walkableRadius, *h.chf) || !rcBuildDistanceField(&rc, *h.chf) ||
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
  // Vertices in the Recast frame, walkable areas from the slope.
  std::vector<float> verts;
  verts.reserve(mesh.vertices.size() * 3);
  for (const auto& v : mesh.vertices) {
    const Eigen::Vector3f r = ToRecast(v);
    verts.insert(verts.end(), {r.x(), r.y(), r.z()});
  }
  const size_t nt = mesh.triangles.size();
  std::vector<int> tris(nt * 3);
  std::vector<unsigned char> areas(nt, RC_NULL_AREA);
  std::vector<float> tri_bounds(nt * 4);
  const double min_nz = std::cos(a.max_slope_deg * M_PI / 180.0);
  for (size_t t = 0; t < nt; ++t) {
    for (int i = 0; i < 3; ++i) tris[t * 3 + i] = static_cast<int>(mesh.triangles[t][i]);
    const Eigen::Vector3d n = mesh.area_normal(t).cast<double>().normalized();
    const double nz = o.double_sided_floors ? std::abs(n.z()) : n.z();
    const bool never = t < o.never_walkable.size() && o.never_walkable[t];
    if (nz > min_nz && !never) areas[t] = RC_WALKABLE_AREA;
    float* b = &tri_bounds[t * 4];
    b[0] = b[1] = 1e30f;
    b[2] = b[3] = -1e30f;
    for (int i = 0; i < 3; ++i) {
      const float* v = &verts[tris[t * 3 + i] * 3];
      b[0] = std::min(b[0], v[0]);
      b[1] = std::min(b[1], v[2]);
      b[2] = std::max(b[2], v[0]);
      b[3] = std::max(b[3], v[2]);
    }
  }
  float bmin[3], bmax[3];
  rcCalcBounds(verts.data(), static_cast<int>(mesh.vertices.size()), bmin, bmax);

  rcConfig cfg{};
  cfg.cs = static_cast<float>(o.cell_m);
  cfg.ch = static_cast<float>(o.cell_height_m);
  cfg.walkableSlopeAngle = static_cast<float>(a.max_slope_deg);
  cfg.walkableHeight = static_cast<int>(std::ceil(a.height_m / cfg.ch));
  cfg.walkableClimb = static_cast<int>(std::floor(a.max_step_m / cfg.ch + 1e-6));
  cfg.walkableRadius = static_cast<int>(std::ceil(a.radius_m / cfg.cs - 1e-6));
  cfg.maxEdgeLen = static_cast<int>(6.0 / cfg.cs);
  cfg.maxSimplificationError = 1.3f;
  cfg.minRegionArea = static_cast<int>(std::lround(0.25 / (cfg.cs * cfg.cs)));  // 0.25 m²
  cfg.mergeRegionArea = static_cast<int>(std::lround(1.0 / (cfg.cs * cfg.cs)));
  cfg.maxVertsPerPoly = 6;
  cfg.tileSize = o.tile_cells;
  cfg.borderSize = cfg.walkableRadius + 3;
  cfg.detailSampleDist = 6.0f * cfg.cs;
  cfg.detailSampleMaxError = cfg.ch;
  std::memcpy(cfg.bmin, bmin, sizeof(bmin));
  std::memcpy(cfg.bmax, bmax, sizeof(bmax));

  const float tile_m = cfg.tileSize * cfg.cs;
  const int tiles_x = static_cast<int>(std::ceil((bmax[0] - bmin[0]) / tile_m));
  const int tiles_y = static_cast<int>(std::ceil((bmax[2] - bmin[2]) / tile_m));
  RecastLog rc(ctx);
  std::vector<std::string> tiles;
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < tiles_x; ++tx) {
      if (ctx.cancelled()) return ctx.CheckCancelled("navmesh");
      auto tile = BuildTile(rc, cfg, tx, ty, bmin, verts, tris, areas, tri_bounds, o);
      if (!tile.ok()) return tile.status();
      if (!tile->empty()) tiles.push_back(std::move(*tile));
      ctx.Progress("navmesh", static_cast<double>(ty * tiles_x + tx) / (tiles_x * tiles_y));
    }
  }
  return NavMesh::FromTiles(a, bmin, tile_m, std::move(tiles));
}

}  // namespace covplan
