#include "core/model/internal/gltf_primitive_check.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_format.h"
#include "covplan/internal/gltf_subset.pb.h"

namespace covplan::internal {
namespace {

using Asset = GltfAsset;

// glTF 2.0 primitive modes (spec, "meshes.primitives.mode"); 4 (TRIANGLES) when absent.
constexpr int64_t kLineLoop = 2, kLineStrip = 3, kTriangles = 4, kTriangleStrip = 5,
                  kTriangleFan = 6;

template <typename T>
const T* Item(const google::protobuf::RepeatedPtrField<T>& list, int64_t i) {
  return i >= 0 && i < list.size() ? &list.Get(static_cast<int>(i)) : nullptr;
}

// The bytes of the asset's buffers, decoded once each: the GLB's BIN chunk (the buffer without
// a uri) or a base64 data URI; nullopt for anything else (an external file, which one uploaded
// file cannot bring).
class Buffers {
 public:
  Buffers(const Asset& asset, std::string_view glb_bin) : asset_(asset), glb_bin_(glb_bin) {}

  std::optional<std::string_view> Get(int64_t index) {
    if (const auto it = decoded_.find(index); it != decoded_.end()) return it->second;
    const Asset::Buffer* buffer = Item(asset_.buffers(), index);
    if (buffer == nullptr) return std::nullopt;
    if (!buffer->has_uri()) {
      if (glb_bin_.empty()) return std::nullopt;
      return glb_bin_;
    }
    const absl::string_view text = buffer->uri();
    const size_t comma = text.find(',');
    if (!absl::StartsWith(text, "data:") || comma == absl::string_view::npos ||
        !absl::EndsWith(text.substr(0, comma), ";base64")) {
      return std::nullopt;
    }
    std::string bytes;
    if (!absl::Base64Unescape(text.substr(comma + 1), &bytes)) return std::nullopt;
    return decoded_.emplace(index, std::move(bytes)).first->second;
  }

  const Asset& asset() const { return asset_; }

 private:
  const Asset& asset_;
  std::string_view glb_bin_;
  std::map<int64_t, std::string> decoded_;
};

// The indices of an index accessor, located once (bufferView offset + accessor offset, the
// view's byteStride if it has one, as assimp reads them) and then read one by one.
struct IndexReader {
  std::string_view bytes;  // empty for an accessor without buffer view: all zeros (spec)
  int64_t at = 0, stride = 0, size = 0;

  // Index `i`, or nullopt past the end of its buffer.
  std::optional<int64_t> Read(int64_t i) const {
    if (size == 0) return 0;
    const int64_t from = at + i * stride;
    if (from + size > static_cast<int64_t>(bytes.size())) return std::nullopt;
    int64_t value = 0;
    for (int64_t b = size - 1; b >= 0; --b) {  // little-endian (spec, "Binary Data Storage")
      value = (value << 8) | static_cast<unsigned char>(bytes[from + b]);
    }
    return value;
  }
};

// nullopt when the indices cannot be read from this file (sparse, not unsigned, an external
// buffer, offsets past any upload).
std::optional<IndexReader> LocateIndices(Buffers& buffers, const Asset::Accessor& accessor) {
  if (accessor.has_sparse()) return std::nullopt;
  if (!accessor.has_buffer_view()) return IndexReader{};
  const Asset::BufferView* view = Item(buffers.asset().buffer_views(), accessor.buffer_view());
  if (view == nullptr) return std::nullopt;
  IndexReader r;
  // UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT (spec, "accessor.componentType").
  const int64_t type = accessor.component_type();
  r.size = type == 5121 ? 1 : type == 5123 ? 2 : type == 5125 ? 4 : 0;
  if (r.size == 0) return std::nullopt;
  const auto bytes = buffers.Get(view->buffer());
  // Offsets beyond 2^40 cannot be in an upload: refused before the sums could overflow.
  constexpr int64_t kMaxOffset = int64_t{1} << 40;
  if (!bytes || view->byte_offset() < 0 || view->byte_offset() > kMaxOffset ||
      accessor.byte_offset() < 0 || accessor.byte_offset() > kMaxOffset ||
      view->byte_stride() > kMaxOffset) {
    return std::nullopt;
  }
  r.bytes = *bytes;
  r.at = view->byte_offset() + accessor.byte_offset();
  r.stride = std::max(view->byte_stride(), r.size);
  return r;
}

absl::Status CheckPrimitive(Buffers& buffers, const Asset::Primitive& primitive, int m, int p) {
  auto refuse = [&](const std::string& why) {
    return absl::InvalidArgumentError(absl::StrFormat("glTF mesh %d primitive %d: %s", m, p, why));
  };
  const Asset& asset = buffers.asset();
  const int64_t mode = primitive.has_mode() ? primitive.mode() : kTriangles;
  if (mode < 0 || mode > 6) return refuse("its mode is not one of glTF's 0-6");
  const Asset::Accessor* position = nullptr;
  if (primitive.attributes().has_position()) {
    position = Item(asset.accessors(), primitive.attributes().position());
    if (position == nullptr) {
      return refuse("its attribute POSITION names an accessor the file does not have");
    }
  }
  const Asset::Accessor* indices = nullptr;
  if (primitive.has_indices()) {
    indices = Item(asset.accessors(), primitive.indices());
    if (indices == nullptr) return refuse("its indices name an accessor the file does not have");
  }
  // Used by assimp as unsigned counts: a negative one is refused like a short one.
  const int64_t vertices = position == nullptr ? 0 : std::max<int64_t>(position->count(), 0);
  const int64_t elements = indices == nullptr ? vertices : std::max<int64_t>(indices->count(), 0);
  const bool lines = mode == kLineLoop || mode == kLineStrip;
  const bool strip_or_fan = mode == kTriangleStrip || mode == kTriangleFan;
  if ((lines && elements < 2) || (strip_or_fan && elements < 3)) {
    return refuse(absl::StrFormat("a %s of %d %s",
                                  lines ? "line loop or strip" : "triangle strip or fan", elements,
                                  indices != nullptr ? "indices" : "vertices"));
  }
  if (mode == kLineLoop && indices != nullptr) {
    // Usually the first segment settles it; a loop of only bad segments is read to its end.
    const auto reader = LocateIndices(buffers, *indices);
    std::optional<int64_t> previous = reader ? reader->Read(0) : std::nullopt;
    bool closes = false;
    for (int64_t i = 1; previous && i < elements && !closes; ++i) {
      const auto index = reader->Read(i);
      closes = index && *previous < vertices && *index < vertices;
      previous = index;
    }
    if (!previous && !closes) {
      return refuse("a line loop whose indices cannot be read from this file");
    }
    if (!closes) {
      return refuse(absl::StrFormat(
          "a line loop without a segment between two of its %d vertices (the importer cannot "
          "close that loop)",
          vertices));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status CheckGltfPrimitives(std::string_view json, std::string_view glb_bin) {
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = true;  // extensions, materials, nodes, ...: not read here
  auto parse = [&](google::protobuf::Message* message) -> absl::Status {
    const auto parsed = google::protobuf::util::JsonStringToMessage(json, message, options);
    if (parsed.ok()) return absl::OkStatus();
    // The parser's first line says what is wrong; the next ones quote the file's bytes and
    // point a caret at them (binary garbage in a failure reason).
    std::string why(parsed.message());
    why = why.substr(0, why.find('\n'));
    return absl::InvalidArgumentError("its glTF JSON does not parse: " + why);
  };
  // Only a declared 1.x is left to assimp's glTF 1 reader: its glTF 2 reader also takes an
  // asset without "asset" (the glb fuzz target renamed the key and crashed it again). A 1.x
  // asset mostly does not parse as 2.0 (objects where 2.0 has arrays): then only its version
  // is read.
  Asset asset;
  if (auto s = parse(&asset); !s.ok()) {
    GltfVersion version;
    if (parse(&version).ok() && absl::StartsWith(version.asset().version(), "1")) {
      return absl::OkStatus();
    }
    return s;
  }
  if (absl::StartsWith(asset.asset().version(), "1")) return absl::OkStatus();
  Buffers buffers(asset, glb_bin);
  for (int m = 0; m < asset.meshes_size(); ++m) {
    for (int p = 0; p < asset.meshes(m).primitives_size(); ++p) {
      if (auto s = CheckPrimitive(buffers, asset.meshes(m).primitives(p), m, p); !s.ok()) return s;
    }
  }
  return absl::OkStatus();
}

}  // namespace covplan::internal
