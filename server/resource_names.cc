#include "server/resource_names.h"

#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/util/utf8.h"
#include "server/api_error.h"

namespace covplan::server {

absl::Status CheckName(const std::string& name, std::initializer_list<std::string_view> collections,
                       std::string_view field) {
  std::string pattern = "projects/{project}";
  for (std::string_view c : collections) {
    const std::string collection(c), id(c.substr(0, c.size() - 1));  // "models": "{model}"
    absl::StrAppend(&pattern, "/", collection, "/{", id, "}");
  }
  const std::vector<std::string> parts = absl::StrSplit(name, '/');
  bool ok = parts.size() == 2 + 2 * collections.size() && parts[0] == "projects";
  size_t i = 1;
  for (auto c = collections.begin(); ok && c != collections.end(); ++c, i += 2) {
    ok = ValidProjectId(parts[i]) && parts[i + 1] == *c;
  }
  ok = ok && ValidProjectId(parts[i]);
  if (ok) return absl::OkStatus();
  const std::string field_name(field);
  return FieldError(field,
                    absl::StrCat(field_name, " must be ", pattern,
                                 " (ids of 1-63 letters, digits, '-' or '_'), got '",
                                 ToValidUtf8(name, 200), "'"),
                    "MALFORMED_NAME");
}

}  // namespace covplan::server
