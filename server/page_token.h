// List pagination (AIP-158). A page token is opaque to the client: it names the last item of the
// page it ends (its create time and name, so items created or deleted meanwhile shift nothing)
// and the list it belongs to (project, collection and filter), with a checksum against damage
// (not a signature: a token grants nothing, the caller's token decides what it may list). A token
// that does not decode, fails its checksum or was made for another list is INVALID_ARGUMENT (reason
// INVALID_PAGE_TOKEN), never an empty page. page_size 0 is the default (100); above the maximum
// (1000) it is that maximum; below 0 INVALID_ARGUMENT (reason INVALID_PAGE_SIZE).
//
// Thread safety: functions of their arguments.
#ifndef COVPLAN_SERVER_PAGE_TOKEN_H_
#define COVPLAN_SERVER_PAGE_TOKEN_H_

#include <cstdint>
#include <optional>
#include <string>

#include "absl/status/statusor.h"

namespace covplan::server {

inline constexpr int kDefaultPageSize = 100;
inline constexpr int kMaxPageSize = 1000;

// Where a page ends: items are listed in (create time, name) order.
struct PageCursor {
  int64_t create_time_unix_ms = 0;
  std::string name;
};

// The list a token belongs to.
struct PageScope {
  std::string project;
  std::string filter;  // the collection and its filter, e.g. "models", "jobs?state=RUNNING"
};

absl::StatusOr<int> ResolvePageSize(int32_t page_size);
std::string EncodePageToken(const PageScope& scope, const PageCursor& last);
// nullopt for the empty token (the first page).
absl::StatusOr<std::optional<PageCursor>> DecodePageToken(const std::string& token,
                                                          const PageScope& scope);

}  // namespace covplan::server

#endif  // COVPLAN_SERVER_PAGE_TOKEN_H_
