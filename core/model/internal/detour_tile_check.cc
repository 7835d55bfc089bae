#include "core/model/internal/detour_tile_check.h"

#include <DetourNavMesh.h>

#include <cmath>
#include <cstdint>
#include <cstring>

namespace covplan::internal {
namespace {

int64_t Align4(int64_t n) { return (n + 3) & ~int64_t{3}; }

absl::Status Corrupt(const char* what) {
  return absl::DataLossError(std::string("a navmesh tile is corrupt: ") + what);
}

}  // namespace

absl::Status CheckDetourTile(const std::string& tile) {
  if (tile.size() < sizeof(dtMeshHeader)) return Corrupt("shorter than its header");
  dtMeshHeader h;
  std::memcpy(&h, tile.data(), sizeof(h));
  if (h.magic != DT_NAVMESH_MAGIC || h.version != DT_NAVMESH_VERSION) {
    return Corrupt("not a Detour tile of this version");
  }
  for (int count : {h.polyCount, h.vertCount, h.maxLinkCount, h.detailMeshCount,
                    h.detailVertCount, h.detailTriCount, h.bvNodeCount, h.offMeshConCount}) {
    if (count < 0 || count > (1 << 24)) return Corrupt("a negative or huge count");
  }
  // covplan builds no off-mesh connections; the detail mesh has one sub-mesh per polygon.
  if (h.offMeshConCount != 0 || h.offMeshBase != h.polyCount) {
    return Corrupt("off-mesh connections");
  }
  if (h.detailMeshCount != h.polyCount) return Corrupt("detail meshes do not match polygons");
  if (!std::isfinite(h.bvQuantFactor) || h.polyCount > 0xffff) return Corrupt("bad header");
  const int64_t size =
      Align4(sizeof(dtMeshHeader)) + Align4(int64_t{12} * h.vertCount) +
      Align4(int64_t{sizeof(dtPoly)} * h.polyCount) +
      Align4(int64_t{sizeof(dtLink)} * h.maxLinkCount) +
      Align4(int64_t{sizeof(dtPolyDetail)} * h.detailMeshCount) +
      Align4(int64_t{12} * h.detailVertCount) + Align4(int64_t{4} * h.detailTriCount) +
      Align4(int64_t{sizeof(dtBVNode)} * h.bvNodeCount) +
      Align4(int64_t{sizeof(dtOffMeshConnection)} * h.offMeshConCount);
  if (size != static_cast<int64_t>(tile.size())) return Corrupt("its size does not match");

  const char* p = tile.data() + Align4(sizeof(dtMeshHeader));
  const char* verts = p;
  p += Align4(int64_t{12} * h.vertCount);
  const char* polys = p;
  p += Align4(int64_t{sizeof(dtPoly)} * h.polyCount);
  p += Align4(int64_t{sizeof(dtLink)} * h.maxLinkCount);
  const char* details = p;
  p += Align4(int64_t{sizeof(dtPolyDetail)} * h.detailMeshCount);
  p += Align4(int64_t{12} * h.detailVertCount);
  const char* tris = p;
  p += Align4(int64_t{4} * h.detailTriCount);
  const char* bv = p;

  for (int i = 0; i < h.vertCount * 3; ++i) {
    float v;
    std::memcpy(&v, verts + 4 * i, 4);
    if (!std::isfinite(v)) return Corrupt("a non-finite vertex");
  }
  for (int i = 0; i < h.polyCount; ++i) {
    dtPoly poly;
    std::memcpy(&poly, polys + sizeof(dtPoly) * i, sizeof(poly));
    if (poly.vertCount < 3 || poly.vertCount > DT_VERTS_PER_POLYGON ||
        poly.getType() != DT_POLYTYPE_GROUND) {
      return Corrupt("a polygon's vertex count or type");
    }
    for (int j = 0; j < poly.vertCount; ++j) {
      if (poly.verts[j] >= h.vertCount) return Corrupt("a polygon vertex index");
      const unsigned short nei = poly.neis[j];
      if (!(nei & DT_EXT_LINK) && nei != 0 && nei - 1 >= h.polyCount) {
        return Corrupt("a polygon neighbour index");
      }
    }
    dtPolyDetail d;
    std::memcpy(&d, details + sizeof(dtPolyDetail) * i, sizeof(d));
    if (int64_t{d.vertBase} + d.vertCount > h.detailVertCount ||
        int64_t{d.triBase} + d.triCount > h.detailTriCount) {
      return Corrupt("a detail mesh range");
    }
    for (int t = 0; t < d.triCount; ++t) {
      const unsigned char* tri =
          reinterpret_cast<const unsigned char*>(tris) + 4 * (int64_t{d.triBase} + t);
      for (int k = 0; k < 3; ++k) {
        if (tri[k] >= poly.vertCount + d.vertCount) return Corrupt("a detail triangle index");
      }
    }
  }
  for (int i = 0; i < h.bvNodeCount; ++i) {
    dtBVNode node;
    std::memcpy(&node, bv + sizeof(dtBVNode) * i, sizeof(node));
    // Leaves index a polygon; escape nodes jump forward by -i nodes.
    if (node.i >= h.polyCount || (node.i < 0 && i - node.i > h.bvNodeCount)) {
      return Corrupt("a bounding-volume node");
    }
  }
  return absl::OkStatus();
}

}  // namespace covplan::internal
