// Resource names of the API (docs/api.md): projects/{project}/models/{model},
// projects/{project}/jobs/{job}, projects/{project}/jobs/{job}/sessions/{session}.
#ifndef COVPLAN_SERVER_RESOURCE_NAMES_H_
#define COVPLAN_SERVER_RESOURCE_NAMES_H_

#include <initializer_list>
#include <string>
#include <string_view>

#include "absl/status/status.h"

namespace covplan::server {

// The project of a resource name; empty when the name is not projects/{project}/...
inline std::string ProjectOf(const std::string& name) {
  const std::string prefix = "projects/";
  if (name.rfind(prefix, 0) != 0) return "";
  const size_t end = name.find('/', prefix.size());
  return end == std::string::npos ? "" : name.substr(prefix.size(), end - prefix.size());
}

// A project id: 1-63 letters, digits, '-' or '_' (so never a path).
inline bool ValidProjectId(const std::string& p) {
  if (p.empty() || p.size() > 63) return false;
  for (char c : p) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_';
    if (!ok) return false;
  }
  return true;
}

// OK when `name` is projects/{project}/{c1}/{id1}[/{c2}/{id2}...] for the collections given
// (models; jobs; jobs, sessions), every id as a project id (ValidProjectId); else
// INVALID_ARGUMENT (reason MALFORMED_NAME) with a BadRequest naming `field` (AIP-122). Checked
// before the token, so a malformed name is the caller's mistake, not a permission question.
absl::Status CheckName(const std::string& name, std::initializer_list<std::string_view> collections,
                       std::string_view field);

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_RESOURCE_NAMES_H_
