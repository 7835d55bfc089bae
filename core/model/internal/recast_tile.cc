#include "core/model/internal/recast_tile.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace covplan::internal {

void RecastLog::doLog(const rcLogCategory category, const char* msg, const int) {
  if (category == RC_LOG_ERROR) ctx_.Log(LogLevel::kWarning, std::string("recast: ") + msg);
}

RecastInput MakeRecastInput(const TriangleMesh& mesh, const NavMeshOptions& o) {
  RecastInput in;
  in.verts.reserve(mesh.vertices.size() * 3);
  for (const auto& v : mesh.vertices) {
    const Eigen::Vector3f r = ToRecast(v);
    in.verts.insert(in.verts.end(), {r.x(), r.y(), r.z()});
  }
  const size_t nt = mesh.triangles.size();
  in.tris.resize(nt * 3);
  in.areas.assign(nt, RC_NULL_AREA);
  in.tri_bounds.resize(nt * 4);
  const double min_nz = std::cos(o.agent.max_slope_deg * M_PI / 180.0);
  for (size_t t = 0; t < nt; ++t) {
    for (int i = 0; i < 3; ++i) in.tris[t * 3 + i] = static_cast<int>(mesh.triangles[t][i]);
    const Eigen::Vector3d n = mesh.area_normal(t).cast<double>().normalized();
    const double nz = o.double_sided_floors ? std::abs(n.z()) : n.z();
    const bool never = t < o.never_walkable.size() && o.never_walkable[t];
    if (nz > min_nz && !never) in.areas[t] = RC_WALKABLE_AREA;
    float* b = &in.tri_bounds[t * 4];
    b[0] = b[1] = 1e30f;
    b[2] = b[3] = -1e30f;
    for (int i = 0; i < 3; ++i) {
      const float* v = &in.verts[in.tris[t * 3 + i] * 3];
      b[0] = std::min(b[0], v[0]);
      b[1] = std::min(b[1], v[2]);
      b[2] = std::max(b[2], v[0]);
      b[3] = std::max(b[3], v[2]);
    }
  }
  rcCalcBounds(in.verts.data(), static_cast<int>(mesh.vertices.size()), in.bmin, in.bmax);
  return in;
}

rcConfig MakeRecastConfig(const NavMeshOptions& o, const RecastInput& in, int tile_cells) {
  const NavAgent& a = o.agent;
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
  cfg.tileSize = tile_cells;
  cfg.borderSize = cfg.walkableRadius + 3;
  cfg.detailSampleDist = 6.0f * cfg.cs;
  cfg.detailSampleMaxError = cfg.ch;
  std::memcpy(cfg.bmin, in.bmin, sizeof(cfg.bmin));
  std::memcpy(cfg.bmax, in.bmax, sizeof(cfg.bmax));
  return cfg;
}

absl::Status RasterizeTile(rcContext& rc, const rcConfig& base, int tx, int ty,
                           const RecastInput& in, rcConfig& cfg, float tile_bmin[3],
                           float tile_bmax[3], CompactHeightfieldPtr& out) {
  out.reset();
  cfg = base;
  const float tile_m = cfg.tileSize * cfg.cs;
  cfg.bmin[0] = in.bmin[0] + tx * tile_m;
  cfg.bmin[2] = in.bmin[2] + ty * tile_m;
  cfg.bmax[0] = cfg.bmin[0] + tile_m;
  cfg.bmax[2] = cfg.bmin[2] + tile_m;
  std::memcpy(tile_bmin, cfg.bmin, 3 * sizeof(float));
  std::memcpy(tile_bmax, cfg.bmax, 3 * sizeof(float));
  cfg.bmin[0] -= cfg.borderSize * cfg.cs;
  cfg.bmin[2] -= cfg.borderSize * cfg.cs;
  cfg.bmax[0] += cfg.borderSize * cfg.cs;
  cfg.bmax[2] += cfg.borderSize * cfg.cs;
  cfg.width = cfg.tileSize + cfg.borderSize * 2;
  cfg.height = cfg.tileSize + cfg.borderSize * 2;

  // Triangles whose bounds touch the bordered tile.
  std::vector<int> local_tris;
  std::vector<unsigned char> local_areas;
  const size_t nt = in.tris.size() / 3;
  for (size_t t = 0; t < nt; ++t) {
    const float* b = &in.tri_bounds[t * 4];
    if (b[2] < cfg.bmin[0] || b[0] > cfg.bmax[0] || b[3] < cfg.bmin[2] || b[1] > cfg.bmax[2]) {
      continue;
    }
    local_tris.insert(local_tris.end(), &in.tris[t * 3], &in.tris[t * 3] + 3);
    local_areas.push_back(in.areas[t]);
  }
  if (local_tris.empty()) return absl::OkStatus();

  struct HeightfieldDeleter {
    void operator()(rcHeightfield* hf) const { rcFreeHeightField(hf); }
  };
  std::unique_ptr<rcHeightfield, HeightfieldDeleter> hf(rcAllocHeightfield());
  if (!hf ||
      !rcCreateHeightfield(&rc, *hf, cfg.width, cfg.height, cfg.bmin, cfg.bmax, cfg.cs, cfg.ch)) {
    return absl::ResourceExhaustedError("recast: cannot allocate a heightfield tile");
  }
  if (!rcRasterizeTriangles(&rc, in.verts.data(), static_cast<int>(in.verts.size() / 3),
                            local_tris.data(), local_areas.data(),
                            static_cast<int>(local_areas.size()), *hf, cfg.walkableClimb)) {
    return absl::InternalError("recast: rasterisation failed");
  }
  rcFilterLowHangingWalkableObstacles(&rc, cfg.walkableClimb, *hf);
  rcFilterLedgeSpans(&rc, cfg.walkableHeight, cfg.walkableClimb, *hf);
  rcFilterWalkableLowHeightSpans(&rc, cfg.walkableHeight, *hf);
  CompactHeightfieldPtr chf(rcAllocCompactHeightfield());
  if (!chf || !rcBuildCompactHeightfield(&rc, cfg.walkableHeight, cfg.walkableClimb, *hf, *chf)) {
    return absl::ResourceExhaustedError("recast: cannot build the compact heightfield");
  }
  if (!rcErodeWalkableArea(&rc, cfg.walkableRadius, *chf)) {
    return absl::InternalError("recast: erosion by the robot radius failed");
  }
  out = std::move(chf);
  return absl::OkStatus();
}

}  // namespace covplan::internal
