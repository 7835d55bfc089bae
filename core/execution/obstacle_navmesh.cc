#include "core/execution/obstacle_navmesh.h"

#include <DetourCommon.h>
#include <DetourNavMesh.h>
#include <DetourNavMeshBuilder.h>
#include <DetourTileCache.h>
#include <DetourTileCacheBuilder.h>
#include <Recast.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>

#include "absl/strings/str_format.h"
#include "core/model/internal/tile_cache_codec.h"

namespace covplan {
namespace {

// Polygons of the walkable area are walkable (kNavWalkableFlag), like the navmesh stage's.
struct WalkableFlags : public dtTileCacheMeshProcess {
  void process(dtNavMeshCreateParams* params, unsigned char* areas,
               unsigned short* flags) override {
    for (int i = 0; i < params->polyCount; ++i) {
      flags[i] = areas[i] == RC_WALKABLE_AREA ? kNavWalkableFlag : 0;
    }
  }
};

unsigned Log2Ceil(size_t v) {
  unsigned bits = 0;
  while ((size_t{1} << bits) < v) ++bits;
  return std::max(1u, bits);
}

}  // namespace

struct ObstacleNavMesh::Parts {
  dtTileCacheAlloc alloc;
  internal::StoredAsIs comp;
  WalkableFlags flags;
  dtNavMesh* mesh = nullptr;
};

ObstacleNavMesh::~ObstacleNavMesh() {
  view_.reset();
  dtFreeTileCache(cache_);
  if (parts_) dtFreeNavMesh(parts_->mesh);
}

absl::StatusOr<std::unique_ptr<ObstacleNavMesh>> ObstacleNavMesh::Create(
    std::shared_ptr<const NavLayers> layers, int max_obstacles) {
  std::unique_ptr<ObstacleNavMesh> m(new ObstacleNavMesh());
  m->layers_ = std::move(layers);
  m->parts_ = std::make_unique<Parts>();
  const NavLayers& l = *m->layers_;
  const unsigned tile_bits = Log2Ceil(std::max<size_t>(1, l.layers().size()));
  dtTileCacheParams tcp{};
  dtVcopy(tcp.orig, l.origin_rc());
  tcp.cs = l.cell_m();
  tcp.ch = l.cell_height_m();
  tcp.width = l.tile_cells();
  tcp.height = l.tile_cells();
  tcp.walkableHeight = static_cast<float>(l.agent().height_m);
  tcp.walkableRadius = static_cast<float>(l.agent().radius_m);
  tcp.walkableClimb = static_cast<float>(l.agent().max_step_m);
  tcp.maxSimplificationError = 1.3f;
  tcp.maxTiles = 1 << tile_bits;
  tcp.maxObstacles = max_obstacles;
  m->cache_ = dtAllocTileCache();
  if (m->cache_ == nullptr || dtStatusFailed(m->cache_->init(
                                  &tcp, &m->parts_->alloc, &m->parts_->comp, &m->parts_->flags))) {
    return absl::ResourceExhaustedError("detour: cannot initialise the tile cache");
  }
  dtNavMeshParams np{};
  dtVcopy(np.orig, l.origin_rc());
  np.tileWidth = l.tile_cells() * l.cell_m();
  np.tileHeight = np.tileWidth;
  np.maxTiles = 1 << tile_bits;
  np.maxPolys = 1 << (22 - tile_bits);
  m->parts_->mesh = dtAllocNavMesh();
  if (m->parts_->mesh == nullptr || dtStatusFailed(m->parts_->mesh->init(&np))) {
    return absl::ResourceExhaustedError("detour: cannot initialise the execution navmesh");
  }
  // The tile cache reads the shared layers and never writes or frees them (no
  // DT_COMPRESSEDTILE_FREE_DATA).
  for (const auto& blob : l.layers()) {
    auto* data = reinterpret_cast<unsigned char*>(const_cast<char*>(blob.data()));
    dtCompressedTileRef ref = 0;
    if (dtStatusFailed(m->cache_->addTile(data, static_cast<int>(blob.size()), 0, &ref))) {
      return absl::DataLossError("a tile-cache layer is corrupt");
    }
    if (dtStatusFailed(m->cache_->buildNavMeshTile(ref, m->parts_->mesh))) {
      return absl::InternalError("detour: cannot build an execution navmesh tile");
    }
  }
  m->view_ = NavMesh::Over(l.agent(), m->parts_->mesh);
  return m;
}

absl::StatusOr<uint32_t> ObstacleNavMesh::AddCylinder(const Eigen::Vector3f& centre, float radius_m,
                                                      float z_min, float z_max) {
  if (count_ >= static_cast<size_t>(cache_->getParams()->maxObstacles)) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the execution navmesh holds %d obstacles, its limit", cache_->getParams()->maxObstacles));
  }
  // Each request touches up to 8 tile layers (DT_MAX_TOUCHED_TILES); the tile cache queues at
  // most 64 tile rebuilds and drops the rest, so requests are flushed 4 at a time.
  if (queued_ >= 4) {
    if (auto s = Flush(); !s.ok()) return s;
  }
  const Eigen::Vector3f bottom = ToRecast(Eigen::Vector3f(centre.x(), centre.y(), z_min));
  dtObstacleRef ref = 0;
  const dtStatus st =
      cache_->addObstacle(bottom.data(), radius_m, std::max(0.0f, z_max - z_min), &ref);
  if (dtStatusFailed(st)) {
    return absl::ResourceExhaustedError("detour: the tile cache refused an obstacle");
  }
  ++queued_;
  ++count_;
  return ref;
}

absl::Status ObstacleNavMesh::Remove(uint32_t id) {
  if (queued_ >= 4) {
    if (auto s = Flush(); !s.ok()) return s;
  }
  if (dtStatusFailed(cache_->removeObstacle(id))) {
    return absl::InternalError("detour: the tile cache refused to remove an obstacle");
  }
  ++queued_;
  if (count_ > 0) --count_;
  return absl::OkStatus();
}

absl::Status ObstacleNavMesh::Flush() {
  for (int guard = 0; guard < 1 << 20; ++guard) {
    bool done = false;
    if (dtStatusFailed(cache_->update(0, parts_->mesh, &done))) {
      return absl::InternalError("detour: a tile rebuild failed");
    }
    if (done) {
      queued_ = 0;
      return absl::OkStatus();
    }
  }
  return absl::InternalError("detour: the tile cache did not settle");
}

absl::Status ObstacleNavMesh::Update() { return Flush(); }

}  // namespace covplan
