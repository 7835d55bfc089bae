#include "core/model/nav_layers.h"

#include <DetourAlloc.h>
#include <DetourCommon.h>
#include <DetourTileCacheBuilder.h>
#include <Recast.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_format.h"
#include "core/model/internal/recast_tile.h"
#include "core/model/internal/tile_cache_codec.h"
#include "core/util/byte_io.h"
#include "core/util/parallel_for.h"

namespace covplan {
namespace {
constexpr uint32_t kMagic = 0x4c4e5343;  // "CSNL"
constexpr uint32_t kVersion = 1;
}  // namespace

size_t NavLayers::bytes() const {
  size_t n = sizeof(*this);
  for (const auto& l : layers_) n += l.size();
  return n;
}

absl::StatusOr<std::shared_ptr<const NavLayers>> NavLayers::Build(const TriangleMesh& mesh,
                                                                  const NavMeshOptions& o,
                                                                  Context& ctx, int tile_cells) {
  if (tile_cells < 8 || tile_cells > 255) {
    return absl::InvalidArgumentError("tile-cache tiles take 8 to 255 cells a side");
  }
  auto out = std::make_shared<NavLayers>();
  out->agent_ = o.agent;
  out->cell_m_ = static_cast<float>(o.cell_m);
  out->cell_height_m_ = static_cast<float>(o.cell_height_m);
  out->tile_cells_ = tile_cells;
  const internal::RecastInput input = internal::MakeRecastInput(mesh, o);
  const rcConfig cfg = internal::MakeRecastConfig(o, input, tile_cells);
  std::copy(input.bmin, input.bmin + 3, out->origin_rc_);
  const float tile_m = tile_cells * cfg.cs;
  const int tiles_x =
      std::max(1, static_cast<int>(std::ceil((input.bmax[0] - input.bmin[0]) / tile_m)));
  const int tiles_y =
      std::max(1, static_cast<int>(std::ceil((input.bmax[2] - input.bmin[2]) / tile_m)));
  std::vector<std::vector<std::string>> per_tile(static_cast<size_t>(tiles_x) * tiles_y);
  std::vector<absl::Status> errors(per_tile.size());
  ParallelFor(size_t{0}, per_tile.size(), [&](size_t i) {
    if (ctx.cancelled()) return;
    const int tx = static_cast<int>(i % tiles_x), ty = static_cast<int>(i / tiles_x);
    Context quiet;
    internal::RecastLog rc(quiet);
    rcConfig tile_cfg;
    float tile_bmin[3], tile_bmax[3];
    internal::CompactHeightfieldPtr chf;
    errors[i] =
        internal::RasterizeTile(rc, cfg, tx, ty, input, tile_cfg, tile_bmin, tile_bmax, chf);
    if (!errors[i].ok() || !chf) return;
    rcHeightfieldLayerSet* lset = rcAllocHeightfieldLayerSet();
    if (lset == nullptr ||
        !rcBuildHeightfieldLayers(&rc, *chf, tile_cfg.borderSize, tile_cfg.walkableHeight, *lset)) {
      rcFreeHeightfieldLayerSet(lset);
      errors[i] = absl::InternalError("recast: heightfield layers failed");
      return;
    }
    internal::StoredAsIs comp;
    for (int l = 0; l < lset->nlayers; ++l) {
      const rcHeightfieldLayer& layer = lset->layers[l];
      dtTileCacheLayerHeader header{};
      header.magic = DT_TILECACHE_MAGIC;
      header.version = DT_TILECACHE_VERSION;
      header.tx = tx;
      header.ty = ty;
      header.tlayer = l;
      dtVcopy(header.bmin, layer.bmin);
      dtVcopy(header.bmax, layer.bmax);
      header.width = static_cast<unsigned char>(layer.width);
      header.height = static_cast<unsigned char>(layer.height);
      header.minx = static_cast<unsigned char>(layer.minx);
      header.maxx = static_cast<unsigned char>(layer.maxx);
      header.miny = static_cast<unsigned char>(layer.miny);
      header.maxy = static_cast<unsigned char>(layer.maxy);
      header.hmin = static_cast<unsigned short>(layer.hmin);
      header.hmax = static_cast<unsigned short>(layer.hmax);
      unsigned char* data = nullptr;
      int size = 0;
      if (dtStatusFailed(dtBuildTileCacheLayer(&comp, &header, layer.heights, layer.areas,
                                               layer.cons, &data, &size))) {
        errors[i] = absl::InternalError("detour: cannot store a tile-cache layer");
        break;
      }
      per_tile[i].emplace_back(reinterpret_cast<char*>(data), static_cast<size_t>(size));
      dtFree(data);
    }
    rcFreeHeightfieldLayerSet(lset);
  });
  if (ctx.cancelled()) return ctx.CheckCancelled("execution navmesh");
  for (const auto& e : errors) {
    if (!e.ok()) return e;
  }
  for (auto& tile : per_tile) {
    for (auto& layer : tile) out->layers_.push_back(std::move(layer));
  }
  if (out->layers_.size() > (1u << 14)) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the execution navmesh needs %d tile layers, more than Detour's 32-bit references allow",
        out->layers_.size()));
  }
  return std::shared_ptr<const NavLayers>(std::move(out));
}

std::string NavLayers::Serialize() const {
  ByteWriter w;
  w.Put(kMagic);
  w.Put(kVersion);
  w.Put(agent_);
  w.Put(origin_rc_);
  w.Put(cell_m_);
  w.Put(cell_height_m_);
  w.Put(tile_cells_);
  w.Put<uint64_t>(layers_.size());
  for (const auto& l : layers_) w.PutString(l);
  return std::move(w.bytes());
}

absl::StatusOr<std::shared_ptr<const NavLayers>> NavLayers::Deserialize(const std::string& bytes) {
  ByteReader r(bytes);
  uint32_t magic = 0, version = 0;
  auto out = std::make_shared<NavLayers>();
  uint64_t count = 0;
  if (!r.Get(magic) || magic != kMagic || !r.Get(version) || version != kVersion) {
    return absl::DataLossError("not covplan navmesh layers (bad magic or version)");
  }
  if (!r.Get(out->agent_) || !r.Get(out->origin_rc_) || !r.Get(out->cell_m_) ||
      !r.Get(out->cell_height_m_) || !r.Get(out->tile_cells_) || !r.Get(count) ||
      count > (1u << 14) || out->tile_cells_ < 8 || out->tile_cells_ > 255 || !(out->cell_m_ > 0) ||
      !(out->cell_height_m_ > 0)) {
    return absl::DataLossError("navmesh layers file is truncated or out of range");
  }
  out->layers_.resize(count);
  for (auto& l : out->layers_) {
    if (!r.GetString(l) || l.size() < sizeof(dtTileCacheLayerHeader)) {
      return absl::DataLossError("navmesh layers file is truncated");
    }
    dtTileCacheLayerHeader header;
    std::memcpy(&header, l.data(), sizeof(header));
    if (header.magic != DT_TILECACHE_MAGIC || header.version != DT_TILECACHE_VERSION ||
        header.width != out->tile_cells_ || header.height != out->tile_cells_ ||
        l.size() != ((sizeof(header) + 3) & ~size_t{3}) +
                        3 * static_cast<size_t>(header.width) * header.height) {
      return absl::DataLossError("a navmesh layer is corrupt");
    }
  }
  if (!r.AtEnd()) return absl::DataLossError("navmesh layers file has trailing bytes");
  return std::shared_ptr<const NavLayers>(std::move(out));
}

}  // namespace covplan
