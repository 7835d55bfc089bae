#include "core/model/internal/ply_header_check.h"

#include <fstream>

#include "absl/strings/str_format.h"

namespace covplan::internal {

absl::Status CheckPlyHeader(const std::string& path) {
  constexpr size_t kMaxHeaderBytes = 64 << 10;
  std::ifstream in(path, std::ios::binary);
  std::string head(kMaxHeaderBytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  if (head.rfind("ply\n", 0) != 0 && head.rfind("ply\r\n", 0) != 0) {
    return absl::InvalidArgumentError("its first line is not 'ply'");
  }
  for (size_t at = 0; at < head.size();) {
    size_t end = head.find('\n', at);
    if (end == std::string::npos) {
      if (head.size() == kMaxHeaderBytes) break;
      end = head.size();  // the file ends in its header's last line
    }
    std::string line = head.substr(at, end - at);
    // assimp takes "end_header" followed by spaces or tabs (and a \r) as the end too.
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) {
      line.pop_back();
    }
    if (line == "end_header") return absl::OkStatus();
    // A header is text: assimp splits its words at spaces and tabs only, so a control
    // character makes "end_header" another word to it.
    for (unsigned char c : line) {
      if ((c < 0x20 && c != '\t') || c == 0x7f) {
        return absl::InvalidArgumentError(
            absl::StrFormat("a PLY header line holds a control character (byte 0x%02x)", c));
      }
    }
    at = end + 1;
  }
  return absl::InvalidArgumentError(
      "the PLY header does not end (no end_header line in its first 64 KB): the file is cut off");
}

}  // namespace covplan::internal
