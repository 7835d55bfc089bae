// Checks the mesh primitives of a glTF 2.0 asset for the shapes Debian's assimp 5.2 turns into
// memory faults while it builds faces (glTF2Importer::ImportMeshes; assimp issue #6634, the
// defect table of assimp PR #6746). A GLB whose LINE_LOOP primitive had only out-of-range
// indices made it read address 0 (found by fuzz/mesh_loader_fuzzer.cc). Refused:
//  - a primitive mode outside 0-6 (glTF 2.0 spec, "meshes.primitives.mode");
//  - a LINE_LOOP or LINE_STRIP of fewer than 2 elements, a TRIANGLE_STRIP or TRIANGLE_FAN of
//    fewer than 3 (indices if the primitive has them, else POSITION's count): assimp reads past
//    the index list or allocates count - 2 faces in unsigned arithmetic;
//  - a LINE_LOOP none of whose segments joins two vertices POSITION has: assimp drops every
//    such face and then closes the loop through the first face's null index array (checked by
//    experiment on Debian's 5.2.4: one good segment anywhere is enough). Its indices are read
//    from the GLB's BIN chunk or a base64 data URI (an upload is one file: nothing else exists).
// Every accessor a primitive names must exist. Assets that declare glTF 1.x (another schema)
// pass unchecked; one without a version is checked as 2.0, as assimp reads it.
#ifndef COVPLAN_CORE_MODEL_INTERNAL_GLTF_PRIMITIVE_CHECK_H_
#define COVPLAN_CORE_MODEL_INTERNAL_GLTF_PRIMITIVE_CHECK_H_

#include <string_view>

#include "absl/status/status.h"

namespace covplan::internal {

// `json`: the glTF JSON (a .gltf file, or a GLB's JSON chunk); `glb_bin`: the GLB's BIN chunk
// (empty for .gltf). InvalidArgument names the mesh, primitive and reason.
absl::Status CheckGltfPrimitives(std::string_view json, std::string_view glb_bin);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_GLTF_PRIMITIVE_CHECK_H_
