// Resource names of the API (docs/api.md): projects/{project}/models/{model},
// projects/{project}/jobs/{job}, projects/{project}/jobs/{job}/sessions/{session}.
#ifndef COVPLAN_SERVER_RESOURCE_NAMES_H_
#define COVPLAN_SERVER_RESOURCE_NAMES_H_

#include <string>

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

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_RESOURCE_NAMES_H_
