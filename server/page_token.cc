#include "server/page_token.h"

#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/util/sha256.h"
#include "server/api_error.h"

namespace covplan::server {
namespace {

constexpr char kVersion[] = "p1";
constexpr size_t kCheckChars = 16;  // hex digits of the payload's sha256

std::string Check(const std::string& payload) {
  Sha256 h;
  h.Update(payload);
  return h.HexDigest().substr(0, kCheckChars);
}

absl::Status BadToken(std::string_view why) {
  return FieldError("page_token",
                    absl::StrCat("page_token ", std::string(why),
                                 "; pass the next_page_token of the previous page of this same "
                                 "list, or none for the first page"),
                    "INVALID_PAGE_TOKEN");
}

}  // namespace

absl::StatusOr<int> ResolvePageSize(int32_t page_size) {
  if (page_size < 0) {
    return FieldError("page_size",
                      absl::StrCat("page_size must be 0 (the default, ", kDefaultPageSize,
                                   ") or positive (at most ", kMaxPageSize, "), got ", page_size),
                      "INVALID_PAGE_SIZE");
  }
  if (page_size == 0) return kDefaultPageSize;
  return std::min<int>(page_size, kMaxPageSize);
}

std::string EncodePageToken(const PageScope& scope, const PageCursor& last) {
  // Project ids, filters and names hold no newline (resource_names.h).
  const std::string payload = absl::StrJoin({std::string(kVersion), scope.project, scope.filter,
                                             absl::StrCat(last.create_time_unix_ms), last.name},
                                            "\n");
  return absl::WebSafeBase64Escape(payload + "\n" + Check(payload));
}

absl::StatusOr<std::optional<PageCursor>> DecodePageToken(const std::string& token,
                                                          const PageScope& scope) {
  if (token.empty()) return std::nullopt;
  std::string raw;
  if (token.size() > 4096 || !absl::WebSafeBase64Unescape(token, &raw)) {
    return BadToken("is not a token of this server");
  }
  const std::vector<std::string> parts = absl::StrSplit(raw, '\n');
  if (parts.size() != 6 || parts[0] != kVersion) return BadToken("is not a token of this server");
  const std::string payload = raw.substr(0, raw.size() - parts[5].size() - 1);
  if (parts[5] != Check(payload)) return BadToken("is damaged (its checksum does not match)");
  if (parts[1] != scope.project || parts[2] != scope.filter) {
    return BadToken("belongs to another list (another project or filter)");
  }
  PageCursor cursor;
  if (!absl::SimpleAtoi(parts[3], &cursor.create_time_unix_ms)) {
    return BadToken("is not a token of this server");
  }
  cursor.name = parts[4];
  return cursor;
}

}  // namespace covplan::server
