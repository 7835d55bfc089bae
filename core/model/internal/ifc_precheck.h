// Checks an IFC (STEP, ISO 10303-21) file's header before assimp reads it. Debian's assimp 5.2
// takes the first entry of FILE_SCHEMA's schema list without looking whether there is one: a
// header "FILE_SCHEMA(());" followed by any other line made it read through a wild pointer (126
// bytes, found by fuzz/mesh_loader_fuzzer.cc; minimised to 32). The check reads the header lines
// as assimp does (each line trimmed, up to "DATA;") and refuses a FILE_SCHEMA whose schema list
// is empty. Everything else in the file is left to assimp.
#ifndef COVPLAN_CORE_MODEL_INTERNAL_IFC_PRECHECK_H_
#define COVPLAN_CORE_MODEL_INTERNAL_IFC_PRECHECK_H_

#include <string>

#include "absl/status/status.h"

namespace covplan::internal {

absl::Status PrecheckIfc(const std::string& path);

}  // namespace covplan::internal

#endif  // COVPLAN_CORE_MODEL_INTERNAL_IFC_PRECHECK_H_
