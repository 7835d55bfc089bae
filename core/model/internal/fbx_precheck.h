// Checks an FBX file's object graph before assimp reads it. Debian's assimp 5.2 converts the
// node tree by recursion from the root along the connections ("C" records: child, parent) between
// Model objects, without looking for cycles: a model connected to itself as its own parent
// overflowed the stack (28 KB of ASCII FBX, found by fuzz/mesh_loader_fuzzer.cc). The check
// reads the Model ids of the top-level Objects section and the connections of the Connections
// section, for ASCII (FBX 7 text) and binary ("Kaydara FBX Binary", node records as documented
// by Blender's FBX notes and assimp's FBXBinaryTokenizer.cpp) files, and refuses a cycle among
// Models, a Geometry's Layer element without a value (assimp reads its index from a token that is
// not there: a null read, 193 bytes minimised), and a Model property of type KTime or
// ColorAndAlpha (assimp's node metadata has no case for them: ai_assert(false), an abort). A
// file it cannot parse is left to assimp, which reports its own error.
#ifndef COVPLAN_CORE_MODEL_INTERNAL_FBX_PRECHECK_H_
#define COVPLAN_CORE_MODEL_INTERNAL_FBX_PRECHECK_H_

#include <string>

#include "absl/status/status.h"

namespace covplan::internal {

// `bytes` is the whole file.
absl::Status PrecheckFbx(const std::string& bytes);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_FBX_PRECHECK_H_
