// Checks a PLY file's header and size before assimp reads it. Debian's assimp 5.2 segfaults on
// a binary PLY shorter than its header announces and loops forever on a header cut before
// end_header (both found by fuzz/mesh_loader_fuzzer.cc; a cut-off upload or export looks like
// that), and reads an ASCII body on past its end with list lengths beyond their count type (7.7 GB
// for 135 bytes). The check: a complete header ("ply", a known format, elements and properties of
// known types, end_header); for binary files, at least as many bytes as the elements need (list
// properties counted at their length field only: their entries come on top); for ASCII files, a
// line per element holding its values, each list length within its count type.
#ifndef COVPLAN_CORE_MODEL_INTERNAL_PLY_PRECHECK_H_
#define COVPLAN_CORE_MODEL_INTERNAL_PLY_PRECHECK_H_

#include <string>

#include "absl/status/status.h"

namespace covplan::internal {

absl::Status PrecheckPly(const std::string& path);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_PLY_PRECHECK_H_
