#include "core/model/internal/glb_precheck.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <string_view>

#include "absl/strings/str_format.h"
#include "core/model/internal/gltf_primitive_check.h"

namespace covplan::internal {
namespace {

constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"

uint32_t U32(const std::string& b, size_t at) {  // little-endian, as the spec says
  uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[at + i]);
  return v;
}

}  // namespace

bool LooksLikeGlb(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[4] = {};
  return in.read(magic, 4) && std::memcmp(magic, "glTF", 4) == 0;
}

absl::Status PrecheckGlb(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  if (bytes.size() < 20 || bytes.compare(0, 4, "glTF") != 0) {
    return absl::InvalidArgumentError("not a binary glTF file: no complete GLB header");
  }
  const uint32_t version = U32(bytes, 4), length = U32(bytes, 8);
  if (version != 1 && version != 2) {
    return absl::InvalidArgumentError(absl::StrFormat("GLB version %u is not 1 or 2", version));
  }
  if (length > bytes.size()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("its GLB header announces %u bytes, the file has %zu: it is cut off",
                        length, bytes.size()));
  }
  if (length < 20) {  // the header and a chunk header (version 2), or version 1's header
    return absl::InvalidArgumentError(
        absl::StrFormat("its GLB header announces %u bytes, fewer than the header itself", length));
  }
  if (version == 1) {  // KHR_binary_glTF: contentLength, contentFormat 0 (JSON), then the body
    const uint32_t content = U32(bytes, 12), format = U32(bytes, 16);
    if (format != 0 || content > length - 20) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "its GLB 1 content (%u bytes, format %u) does not fit the file's %u bytes", content,
          format, length));
    }
    return absl::OkStatus();
  }
  // Version 2: chunks of (length, type, data) up to `length`; the first is the JSON.
  size_t at = 12;
  std::string_view json, bin;
  for (int chunk = 0; at < length; ++chunk) {
    if (length - at < 8) {
      return absl::InvalidArgumentError(
          absl::StrFormat("GLB chunk %d has no complete header (at byte %zu)", chunk, at));
    }
    const uint32_t chunk_length = U32(bytes, at), type = U32(bytes, at + 4);
    if (chunk == 0 && type != kChunkJson) {
      return absl::InvalidArgumentError("the first GLB chunk is not JSON");
    }
    if (chunk_length > length - at - 8) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "GLB chunk %d (%s) announces %u bytes, only %zu follow: the file is cut off or corrupt",
          chunk,
          type == kChunkJson  ? "JSON"
          : type == kChunkBin ? "BIN"
                              : "unknown",
          chunk_length, length - at - 8));
    }
    const std::string_view data = std::string_view(bytes).substr(at + 8, chunk_length);
    if (chunk == 0) json = data;
    if (chunk == 1 && type == kChunkBin) bin = data;
    at += 8 + size_t{chunk_length};
  }
  return CheckGltfPrimitives(json, bin);
}

}  // namespace covplan::internal
