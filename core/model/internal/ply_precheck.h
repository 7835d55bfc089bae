// Checks a PLY file's header and size before assimp reads it. Debian's assimp 5.2 segfaults on
// a binary PLY shorter than its header announces and loops forever on a header cut before
// end_header (both found by fuzz/mesh_loader_fuzzer.cc; a cut-off upload or export looks like
// that). The check: a complete header ("ply", a known format, elements and properties of known
// types, end_header) and, for binary files, at least as many bytes as the elements need (list
// properties counted at their length field only: their entries come on top).
#ifndef COVPLAN_CORE_MODEL_INTERNAL_PLY_PRECHECK_H_
#define COVPLAN_CORE_MODEL_INTERNAL_PLY_PRECHECK_H_

#include <string>

#include "absl/status/status.h"

namespace covplan::internal {

absl::Status PrecheckPly(const std::string& path);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_PLY_PRECHECK_H_
