// Checks a Detour tile's bytes before dtNavMesh::addTile sees them. Detour trusts tile data
// completely (counts, offsets, indices), so a corrupt navmesh.bin would crash it (fuzzed by
// fuzz/bundle_codec_fuzzer.cc). The layout follows DetourNavMesh.cpp's addTile: header, then
// verts, polys, links, detail meshes, detail verts, detail triangles, BV tree, off-mesh
// connections, each 4-byte aligned.
#ifndef COVPLAN_CORE_MODEL_INTERNAL_DETOUR_TILE_CHECK_H_
#define COVPLAN_CORE_MODEL_INTERNAL_DETOUR_TILE_CHECK_H_

#include <string>

#include "absl/status/status.h"

namespace covplan::internal {

absl::Status CheckDetourTile(const std::string& tile);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_DETOUR_TILE_CHECK_H_
