// Checks a binary glTF (GLB) file's header and chunk lengths before assimp reads it. Debian's
// assimp 5.2 allocates whatever the JSON chunk's length field says: 18 KB of GLB announcing a
// 4.29 GB chunk made it take 4.8 GB of memory and 25 s (found by fuzz/mesh_loader_fuzzer.cc).
// The check (glTF 2.0 spec, "Binary glTF Layout"; glTF 1.0's KHR_binary_glTF for version 1):
// the 12-byte header ("glTF", version 1 or 2, total length), a total length within the file,
// and every chunk (length, type, data) inside it, the first one JSON. A version 2 file's mesh
// primitives are then checked too (gltf_primitive_check.h).
#ifndef COVPLAN_CORE_MODEL_INTERNAL_GLB_PRECHECK_H_
#define COVPLAN_CORE_MODEL_INTERNAL_GLB_PRECHECK_H_

#include <string>

#include "absl/status/status.h"

namespace covplan::internal {

// True when the file starts with the GLB magic "glTF" (whatever its extension).
bool LooksLikeGlb(const std::string& path);
absl::Status PrecheckGlb(const std::string& path);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_GLB_PRECHECK_H_
