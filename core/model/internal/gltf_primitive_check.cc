#include "core/model/internal/gltf_primitive_check.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_format.h"

namespace covplan::internal {
namespace {

using google::protobuf::Struct;
using google::protobuf::Value;

// glTF 2.0 primitive modes (spec, "meshes.primitives.mode").
constexpr int64_t kLineLoop = 2, kLineStrip = 3, kTriangleStrip = 5, kTriangleFan = 6;

const Value* Field(const Struct& s, const char* key) {
  const auto it = s.fields().find(key);
  return it == s.fields().end() ? nullptr : &it->second;
}

// A non-negative integer (JSON has only doubles), or nullopt.
std::optional<int64_t> Integer(const Value* v) {
  if (v == nullptr || v->kind_case() != Value::kNumberValue) return std::nullopt;
  const double d = v->number_value();
  if (!(d >= 0 && d < 9.0e15) || std::floor(d) != d) return std::nullopt;
  return static_cast<int64_t>(d);
}

int64_t IntegerOr(const Struct& s, const char* key, int64_t fallback) {
  return Integer(Field(s, key)).value_or(fallback);
}

// Element `i` of the top-level array `key` when it is an object, else null.
const Struct* Item(const Struct& root, const char* key, int64_t i) {
  const Value* list = Field(root, key);
  if (list == nullptr || list->kind_case() != Value::kListValue) return nullptr;
  if (i < 0 || i >= list->list_value().values_size()) return nullptr;
  const Value& item = list->list_value().values(static_cast<int>(i));
  return item.kind_case() == Value::kStructValue ? &item.struct_value() : nullptr;
}

// The bytes of the file's buffers, decoded once each: the GLB's BIN chunk (the buffer without
// a uri) or a base64 data URI; nullopt for anything else (an external file, which one uploaded
// file cannot bring).
class Buffers {
 public:
  Buffers(const Struct& root, std::string_view glb_bin) : root_(root), glb_bin_(glb_bin) {}

  std::optional<std::string_view> Get(int64_t index) {
    if (const auto it = decoded_.find(index); it != decoded_.end()) return it->second;
    const Struct* buffer = Item(root_, "buffers", index);
    if (buffer == nullptr) return std::nullopt;
    const Value* uri = Field(*buffer, "uri");
    if (uri == nullptr) {
      if (glb_bin_.empty()) return std::nullopt;
      return glb_bin_;
    }
    if (uri->kind_case() != Value::kStringValue) return std::nullopt;
    const absl::string_view text = uri->string_value();
    const size_t comma = text.find(',');
    if (!absl::StartsWith(text, "data:") || comma == absl::string_view::npos ||
        !absl::EndsWith(text.substr(0, comma), ";base64")) {
      return std::nullopt;
    }
    std::string bytes;
    if (!absl::Base64Unescape(text.substr(comma + 1), &bytes)) return std::nullopt;
    return decoded_.emplace(index, std::move(bytes)).first->second;
  }

  const Struct& root() const { return root_; }

 private:
  const Struct& root_;
  std::string_view glb_bin_;
  std::map<int64_t, std::string> decoded_;
};

// Index `i` of an index accessor, read as assimp does (bufferView offset + accessor offset,
// the view's byteStride if it has one); nullopt when it cannot be read from this file.
std::optional<int64_t> ReadIndex(Buffers& buffers, const Struct& accessor, int64_t i) {
  const Struct& root = buffers.root();
  if (Field(accessor, "sparse") != nullptr) return std::nullopt;
  const Value* view_field = Field(accessor, "bufferView");
  if (view_field == nullptr) return 0;  // no buffer view: all zeros (spec, "accessors")
  const Struct* view = Item(root, "bufferViews", Integer(view_field).value_or(-1));
  if (view == nullptr) return std::nullopt;
  int64_t size = 0;
  switch (IntegerOr(accessor, "componentType", 0)) {
    case 5121:
      size = 1;
      break;  // UNSIGNED_BYTE
    case 5123:
      size = 2;
      break;  // UNSIGNED_SHORT
    case 5125:
      size = 4;
      break;  // UNSIGNED_INT
    default:
      return std::nullopt;
  }
  const auto bytes = buffers.Get(IntegerOr(*view, "buffer", -1));
  if (!bytes) return std::nullopt;
  const int64_t stride = std::max(IntegerOr(*view, "byteStride", 0), size);
  const int64_t at =
      IntegerOr(*view, "byteOffset", 0) + IntegerOr(accessor, "byteOffset", 0) + i * stride;
  if (at + size > static_cast<int64_t>(bytes->size())) return std::nullopt;
  int64_t value = 0;
  for (int64_t b = size - 1; b >= 0; --b) {  // little-endian (spec, "Binary Data Storage")
    value = (value << 8) | static_cast<unsigned char>((*bytes)[at + b]);
  }
  return value;
}

absl::Status CheckPrimitive(Buffers& buffers, const Struct& primitive, int64_t m, int64_t p) {
  const Struct& root = buffers.root();
  auto refuse = [&](const std::string& why) {
    return absl::InvalidArgumentError(absl::StrFormat("glTF mesh %d primitive %d: %s", m, p, why));
  };
  const Value* mode_field = Field(primitive, "mode");
  const auto mode = mode_field == nullptr ? std::optional<int64_t>(4) : Integer(mode_field);
  if (!mode || *mode > 6) return refuse("its mode is not one of glTF's 0-6");
  // The accessors it names, which must exist.
  const Struct* attributes = nullptr;
  if (const Value* a = Field(primitive, "attributes");
      a != nullptr && a->kind_case() == Value::kStructValue) {
    attributes = &a->struct_value();
  }
  const Struct* position = nullptr;
  if (attributes != nullptr) {
    for (const auto& [name, value] : attributes->fields()) {
      const Struct* accessor = Item(root, "accessors", Integer(&value).value_or(-1));
      if (accessor == nullptr) {
        return refuse("its attribute " + name + " names an accessor the file does not have");
      }
      if (name == "POSITION") position = accessor;
    }
  }
  const Struct* indices = nullptr;
  if (const Value* i = Field(primitive, "indices"); i != nullptr) {
    indices = Item(root, "accessors", Integer(i).value_or(-1));
    if (indices == nullptr) return refuse("its indices name an accessor the file does not have");
  }
  const int64_t vertices = position == nullptr ? 0 : IntegerOr(*position, "count", 0);
  const int64_t elements = indices == nullptr ? vertices : IntegerOr(*indices, "count", 0);
  const bool lines = *mode == kLineLoop || *mode == kLineStrip;
  const bool strip_or_fan = *mode == kTriangleStrip || *mode == kTriangleFan;
  if ((lines && elements < 2) || (strip_or_fan && elements < 3)) {
    return refuse(absl::StrFormat("a %s of %d %s",
                                  lines ? "line loop or strip" : "triangle strip or fan", elements,
                                  indices != nullptr ? "indices" : "vertices"));
  }
  if (*mode == kLineLoop && indices != nullptr) {
    // Usually the first segment settles it; a loop of only bad segments is read to its end.
    std::optional<int64_t> previous = ReadIndex(buffers, *indices, 0);
    bool closes = false;
    for (int64_t i = 1; previous && i < elements && !closes; ++i) {
      const auto index = ReadIndex(buffers, *indices, i);
      if (!index) previous.reset();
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
  Struct root;
  const auto parsed = google::protobuf::util::JsonStringToMessage(json, &root);
  if (!parsed.ok()) {
    return absl::InvalidArgumentError("its glTF JSON does not parse: " +
                                      std::string(parsed.message()));
  }
  const Struct* asset = nullptr;
  if (const Value* a = Field(root, "asset");
      a != nullptr && a->kind_case() == Value::kStructValue) {
    asset = &a->struct_value();
  }
  const Value* version = asset == nullptr ? nullptr : Field(*asset, "version");
  if (version == nullptr || version->kind_case() != Value::kStringValue ||
      !absl::StartsWith(version->string_value(), "2")) {
    return absl::OkStatus();  // glTF 1.0 (or no asset at all: assimp refuses that itself)
  }
  Buffers buffers(root, glb_bin);
  const Value* meshes = Field(root, "meshes");
  if (meshes == nullptr || meshes->kind_case() != Value::kListValue) return absl::OkStatus();
  for (int m = 0; m < meshes->list_value().values_size(); ++m) {
    const Value& mesh = meshes->list_value().values(m);
    if (mesh.kind_case() != Value::kStructValue) continue;
    const Value* primitives = Field(mesh.struct_value(), "primitives");
    if (primitives == nullptr || primitives->kind_case() != Value::kListValue) continue;
    for (int p = 0; p < primitives->list_value().values_size(); ++p) {
      const Value& primitive = primitives->list_value().values(p);
      if (primitive.kind_case() != Value::kStructValue) continue;
      if (auto s = CheckPrimitive(buffers, primitive.struct_value(), m, p); !s.ok()) {
        return s;
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace covplan::internal
