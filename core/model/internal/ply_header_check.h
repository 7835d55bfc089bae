// The one format check before assimp reads a file, because a hang is the one fault the
// converter's sandbox (core/model/sandboxed_conversion.h) only ends at its timeout: assimp 5.2
// reads a PLY header for ever when it has no end_header line its word splitter sees (a file cut
// off in its header, or "end_header" followed by a vertical tab). Constant cost: it reads the
// header only, at most 64 KB. Every other malformed file is the sandbox's to contain.
#ifndef COVPLAN_CORE_MODEL_INTERNAL_PLY_HEADER_CHECK_H_
#define COVPLAN_CORE_MODEL_INTERNAL_PLY_HEADER_CHECK_H_

#include <string>

#include "absl/status/status.h"

namespace covplan::internal {

// OK when the file starts with a "ply" line and, within its first 64 KB, has a line that is
// "end_header" alone (trailing spaces, tabs and \r allowed) before any line with a control
// character.
absl::Status CheckPlyHeader(const std::string& path);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_PLY_HEADER_CHECK_H_
