// Whole-file reads and crash-safe writes. A write goes to a temporary file in the same
// directory, is fsync'ed, then renamed over the destination, so a reader sees either the old
// or the new content, never half of one (needed by the bundle cache and, later, the job store).
#ifndef COVPLAN_CORE_UTIL_FILE_IO_H_
#define COVPLAN_CORE_UTIL_FILE_IO_H_

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace covplan {

absl::StatusOr<std::string> ReadFile(const std::string& path);
absl::Status WriteFileAtomic(const std::string& path, std::string_view bytes);

// Where covplan's run-time files are: $`env_override` when set, else
// <executable>/../share/covplan/<relative> (the build tree and an installed covplan lay them out
// alike), or "share/covplan/<relative>" without /proc, so an error names what is missing.
std::string SharePath(const char* env_override, const std::string& relative);

// This machine's host name (a pod's name in Kubernetes), "host" when it has none.
std::string HostName();

// "<host name>.<pid>": a temporary file's suffix that differs between processes, also between
// hosts (each container's server may be pid 1) that share a folder on a network volume.
std::string ProcessTag();

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_FILE_IO_H_
