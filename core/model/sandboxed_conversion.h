// LoadOrConvert with the conversion in a forked child: the third-party importers (assimp, and
// web-ifc under Node.js) crash, hang or allocate without end on some files, and the sandbox,
// not checks of the formats, is what keeps that from ending the caller. The CLI converts this
// way; the server runs its own converter program (server/converter_main.cc) the same way.
//
// A cache hit loads in the calling process (no importer runs). A conversion runs in the child
// under `sandbox` (core/util/child_process.h), writes the bundle into the cache, and the caller
// loads it from there. The child's progress and warnings go to the caller's Context callbacks
// as they happen (the same stderr). Errors: the conversion's own status, or
//   InvalidArgument  the importer crashed on the file (the signal named, or an exit without
//                    a message: a sanitizer's report);
//   DeadlineExceeded past sandbox.timeout_s (or SIGXCPU past sandbox.cpu_s);
//   ResourceExhausted out of memory (std::bad_alloc in our code, past sandbox.memory_bytes
//                    when set), or killed by SIGKILL.
// Each limit of `sandbox` applies only when set: the CLI sets none (a user at a terminal stops
// a long conversion; a crash is still an error, not the CLI's end).
// Must run before the process starts threads (see RunForked).
#ifndef COVPLAN_CORE_MODEL_SANDBOXED_CONVERSION_H_
#define COVPLAN_CORE_MODEL_SANDBOXED_CONVERSION_H_

#include <string>

#include "absl/status/statusor.h"
#include "core/model/bundle_store.h"
#include "core/util/child_process.h"

namespace covplan {

absl::StatusOr<CachedBundle> LoadOrConvertInChild(const std::string& model_path,
                                                  const v1::ConversionParams& params,
                                                  const std::string& cache_root, Context& ctx,
                                                  const ConversionLimits& limits,
                                                  const ChildLimits& sandbox);

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_SANDBOXED_CONVERSION_H_
