#include "core/model/internal/collada_precheck.h"

#include <expat.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "absl/strings/str_cat.h"

namespace covplan::internal {
namespace {

// assimp reads its element tree by recursion (XmlNodeIterator, ReadSceneNode): a file of nested
// elements overflows its stack long before it runs out of memory. Real exports nest a few dozen.
constexpr size_t kMaxDepth = 1000;

constexpr std::string_view kPrimitives[] = {"triangles", "lines",   "linestrips", "polygons",
                                            "polylist",  "trifans", "tristrips"};

bool IsPrimitive(std::string_view name) {
  return std::find(std::begin(kPrimitives), std::end(kPrimitives), name) != std::end(kPrimitives);
}

// The arrays assimp's ReadDataArray keeps (int_array and the others it ignores).
bool IsReadArray(std::string_view name) {
  return name == "float_array" || name == "IDREF_array" || name == "Name_array";
}

const char* Attribute(const XML_Char** attributes, std::string_view key) {
  for (int i = 0; attributes[i] != nullptr; i += 2) {
    if (key == attributes[i]) return attributes[i + 1];
  }
  return nullptr;
}

// An attribute value or id as shown in a message: long ones cut.
std::string Shown(std::string_view s) {
  constexpr size_t kMax = 40;
  return s.size() <= kMax ? std::string(s) : std::string(s.substr(0, kMax)) + "...";
}

// "#id" -> "id"; anything else (assimp throws on it) -> "".
std::string LocalId(const char* url) {
  if (url == nullptr || url[0] != '#') return {};
  return url + 1;
}

struct Array {
  bool floats = false;
  uint64_t count = 0;
};

struct Accessor {
  std::string source_id;  // the <source> it belongs to
  std::string array_id;
  uint64_t count = 0, offset = 0, stride = 1;
  uint64_t params = 0;
  uint64_t typed_size = 0;  // assimp's Accessor::mSize: 16 per float4x4 param, else 1 per type
  size_t depth = 0;
  int line = 0;
};

// An <input> of mesh geometry (in <vertices> or a primitive) other than VERTEX: it names the
// <source> whose accessor assimp reads the vertex data through.
struct MeshInput {
  std::string semantic;
  std::string source_id;
  int line = 0;
};

// A primitive element inside a <mesh> (<triangles>, <polylist>, ...), as far as read.
struct Primitive {
  std::string name;
  uint64_t count = 0;
  bool vertex_input = false;       // an <input semantic="VERTEX">
  bool position_input = false;     // an <input semantic="POSITION"> of its own
  uint64_t inputs_per_vertex = 1;  // the largest input offset + 1: assimp's numOffsets
  uint64_t vcount_values = 0;
  uint64_t vcount_sum = 0;
  size_t depth = 0;
};

struct Mesh {
  bool position = false;  // a <vertices> with a POSITION input so far
  size_t depth = 0;
};

class Checker {
 public:
  explicit Checker(uint64_t file_bytes) : file_bytes_(file_bytes) {
    parser_ = XML_ParserCreate(nullptr);
    XML_SetUserData(parser_, this);
    XML_SetElementHandler(parser_, &Checker::OnStart, &Checker::OnEnd);
    XML_SetCharacterDataHandler(parser_, &Checker::OnText);
    XML_SetUnknownEncodingHandler(parser_, &Checker::OnUnknownEncoding, nullptr);
  }
  ~Checker() { XML_ParserFree(parser_); }
  Checker(const Checker&) = delete;
  Checker& operator=(const Checker&) = delete;

  absl::Status Run(std::istream& in) {
    std::vector<char> buffer(1 << 20);
    bool last = false;
    while (!last) {
      in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      const auto n = static_cast<int>(in.gcount());
      last = n < static_cast<int>(buffer.size());
      if (XML_Parse(parser_, buffer.data(), n, last ? 1 : 0) != XML_STATUS_OK) {
        if (!error_.empty()) return Refuse(error_line_, error_);
        return Refuse(
            static_cast<int>(XML_GetCurrentLineNumber(parser_)),
            absl::StrCat("not well-formed XML (column ", XML_GetCurrentColumnNumber(parser_) + 1,
                         "): ", XML_ErrorString(XML_GetErrorCode(parser_))));
      }
    }
    return Finish();
  }

 private:
  static absl::Status Refuse(int line, const std::string& why) {
    return absl::InvalidArgumentError(
        absl::StrCat("not a readable COLLADA file: line ", line, ": ", why));
  }

  // Encodings expat does not know (windows-1252, ...): taken byte for byte. Only the markup and
  // the digits matter here, and those are ASCII in every encoding a COLLADA exporter writes.
  static int XMLCALL OnUnknownEncoding(void*, const XML_Char*, XML_Encoding* info) {
    for (int i = 0; i < 256; ++i) info->map[i] = i;
    info->data = nullptr;
    info->convert = nullptr;
    info->release = nullptr;
    return XML_STATUS_OK;
  }
  static void XMLCALL OnStart(void* self, const XML_Char* name, const XML_Char** attributes) {
    static_cast<Checker*>(self)->Start(name, attributes);
  }
  static void XMLCALL OnEnd(void* self, const XML_Char*) { static_cast<Checker*>(self)->End(); }
  static void XMLCALL OnText(void* self, const XML_Char* text, int length) {
    static_cast<Checker*>(self)->Text(std::string_view(text, static_cast<size_t>(length)));
  }

  int Line() const { return static_cast<int>(XML_GetCurrentLineNumber(parser_)); }

  void Fail(std::string why) {
    if (!error_.empty()) return;
    error_ = std::move(why);
    error_line_ = Line();
    XML_StopParser(parser_, XML_FALSE);
  }

  // A count, offset or stride attribute: absent leaves `value` as it is. Each counted thing takes
  // at least a byte of the file, so a number above the file's size is refused before assimp
  // reserves memory for it.
  bool Number(const XML_Char** attributes, const char* key, const std::string& element,
              uint64_t& value) {
    const char* text = Attribute(attributes, key);
    if (text == nullptr) return true;
    std::string_view s(text);
    while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
    while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
    uint64_t v = 0;
    for (char c : s) {
      if (c < '0' || c > '9') {
        Fail(absl::StrCat("<", element, "> ", key, "=\"", Shown(text), "\" is not a whole number"));
        return false;
      }
      v = v * 10 + static_cast<uint64_t>(c - '0');
      if (v > file_bytes_) {
        Fail(absl::StrCat("<", element, "> ", key, "=\"", Shown(text),
                          "\" is more than the file's ", file_bytes_, " bytes can hold"));
        return false;
      }
    }
    if (s.empty()) {
      Fail(absl::StrCat("<", element, "> ", key, "=\"\" is not a whole number"));
      return false;
    }
    value = v;
    return true;
  }

  void RegisterId(const char* id) {
    if (id == nullptr || *id == '\0') return;
    auto [it, inserted] = id_lines_.emplace(id, Line());
    if (!inserted) {
      Fail(absl::StrCat("id \"", Shown(id), "\" is used again (first on line ", it->second,
                        "); ids must be unique"));
    }
  }

  void Start(const char* element, const XML_Char** attributes) {
    // What the parent is matters twice; asked before the name joins the open ones.
    const bool in_controllers = !open_.empty() && open_.back() == "library_controllers";
    const bool in_vertices = !open_.empty() && open_.back() == "vertices";
    open_.emplace_back(element);
    const std::string& name = open_.back();
    text_ = TextKind::kNone;
    if (open_.size() > kMaxDepth) {
      return Fail(absl::StrCat("elements nested more than ", kMaxDepth, " deep"));
    }
    if (name == "controller" && in_controllers) {
      return Fail(
          "controllers (skins, morphs) are not supported: covplan reads static geometry; export "
          "the model without them");
    }
    const char* id = Attribute(attributes, "id");
    if (name == "source") {
      RegisterId(id);
      sources_.push_back({id == nullptr ? "" : id, open_.size()});
    } else if (IsReadArray(name)) {
      RegisterId(id);
      Array array;
      array.floats = name == "float_array";
      if (!Number(attributes, "count", name, array.count)) return;
      if (id != nullptr) arrays_[id] = array;
    } else if (name == "accessor" && !sources_.empty()) {
      Accessor a;
      a.array_id = LocalId(Attribute(attributes, "source"));
      a.depth = open_.size();
      a.line = Line();
      if (!Number(attributes, "count", name, a.count) ||
          !Number(attributes, "offset", name, a.offset) ||
          !Number(attributes, "stride", name, a.stride)) {
        return;
      }
      accessor_ = a;
    } else if (name == "param" && accessor_) {
      ++accessor_->params;
      if (const char* type = Attribute(attributes, "type")) {
        accessor_->typed_size += std::string_view(type) == "float4x4" ? 16 : 1;
      }
    } else if (name == "mesh") {
      meshes_.push_back({false, open_.size()});
    } else if (!meshes_.empty() && IsPrimitive(name)) {
      Primitive p;
      p.name = name;
      p.depth = open_.size();
      if (!Number(attributes, "count", name, p.count)) return;
      primitives_.push_back(p);
    } else if (name == "input" && !meshes_.empty()) {
      StartInput(in_vertices, attributes);
    } else if (name == "vcount" && !primitives_.empty()) {
      text_ = TextKind::kVcount;
      number_ = 0;
      in_number_ = false;
    } else if (name == "p" && !primitives_.empty()) {
      text_ = TextKind::kIndices;
      StartIndices();
    }
  }

  void StartInput(bool in_vertices, const XML_Char** attributes) {
    const char* semantic_attribute = Attribute(attributes, "semantic");
    const std::string semantic = semantic_attribute == nullptr ? "" : semantic_attribute;
    if (!in_vertices && primitives_.empty()) return;
    if (semantic != "VERTEX") {
      mesh_inputs_.push_back({semantic, LocalId(Attribute(attributes, "source")), Line()});
    }
    if (in_vertices) {
      if (semantic == "POSITION") meshes_.back().position = true;
      return;
    }
    // assimp's ReadIndexData takes every <input> below the primitive, at any depth.
    Primitive& p = primitives_.back();
    uint64_t offset = 0;
    if (!Number(attributes, "offset", "input", offset)) return;
    p.inputs_per_vertex = std::max(p.inputs_per_vertex, offset + 1);
    if (semantic == "VERTEX") p.vertex_input = true;
    if (semantic == "POSITION") p.position_input = true;
  }

  // assimp's ReadPrimitives, run for each <p>: it reserves the indices the primitive's count
  // announces and, when the count is not 0, reads them and copies each vertex's data.
  void StartIndices() {
    const Primitive& p = primitives_.back();
    if (p.count == 0) return;
    uint64_t indices = 0;
    if (p.name == "triangles") indices = 3 * p.count;
    if (p.name == "lines") indices = 2 * p.count;
    if (p.name == "polylist") {
      if (p.vcount_values < p.count) {
        return Fail(absl::StrCat("<polylist> of ", p.count, " polygons has ", p.vcount_values,
                                 " vertex counts (<vcount>) before its <p>"));
      }
      indices = p.vcount_sum;
    }
    if (indices > 0 && p.inputs_per_vertex > file_bytes_ / indices) {
      return Fail(absl::StrCat("<", p.name, "> announces ", indices, " vertices of ",
                               p.inputs_per_vertex, " indices each: more than the file's ",
                               file_bytes_, " bytes can hold"));
    }
    if (!p.vertex_input) {
      return Fail(absl::StrCat("<", p.name, "> has no <input semantic=\"VERTEX\"> before its <p>"));
    }
    if (!p.position_input && !meshes_.back().position) {
      return Fail(absl::StrCat("<", p.name,
                               ">'s vertices have no position: no <input semantic=\"POSITION\"> "
                               "in the mesh's <vertices> before it"));
    }
  }

  void End() {
    const size_t depth = open_.size();
    if (text_ == TextKind::kVcount) EndVcountNumber();
    text_ = TextKind::kNone;
    if (accessor_ && accessor_->depth == depth) {
      Accessor a = std::move(*accessor_);
      accessor_.reset();
      // COLLADA 1.4.1, <accessor>: "The stride attribute must have a value equal to or greater
      // than the number of <param> elements": assimp reads each param at its position in the
      // stride, and a stride of 0 reads past the last value.
      const uint64_t values = std::max<uint64_t>(1, a.params);
      if (a.stride < values) {
        return Fail(absl::StrCat("<accessor> stride ", a.stride, " is less than its ", values,
                                 " values (<param>)"));
      }
      a.source_id = sources_.back().id;
      accessors_by_source_[a.source_id].push_back(accessors_.size());
      accessors_.push_back(std::move(a));
    }
    if (!sources_.empty() && sources_.back().depth == depth) sources_.pop_back();
    if (!primitives_.empty() && primitives_.back().depth == depth) primitives_.pop_back();
    if (!meshes_.empty() && meshes_.back().depth == depth) meshes_.pop_back();
    open_.pop_back();
  }

  void EndVcountNumber() {
    if (!in_number_) return;
    Primitive& p = primitives_.back();
    ++p.vcount_values;
    p.vcount_sum = std::min(p.vcount_sum + number_, std::numeric_limits<uint64_t>::max() / 2);
    in_number_ = false;
    number_ = 0;
  }

  // The text of a <p> or <vcount>: assimp's parsers move on over digits, signs ('-' and '+' in
  // a <p>) and the spaces SkipSpacesAndLineEnd knows, and stop moving on anything else.
  void Text(std::string_view text) {
    if (text_ == TextKind::kNone) return;
    for (char c : text) {
      const bool space = c == ' ' || c == '\t' || c == '\n' || c == '\r';
      const bool digit = c >= '0' && c <= '9';
      const bool sign = text_ == TextKind::kIndices && (c == '-' || c == '+');
      if (!space && !digit && !sign) {
        char shown[8];
        if (c > ' ' && c < 0x7f) {
          std::snprintf(shown, sizeof(shown), "'%c'", c);
        } else {
          std::snprintf(shown, sizeof(shown), "0x%02x", static_cast<unsigned char>(c));
        }
        return Fail(absl::StrCat("<", open_.back(), "> of <", primitives_.back().name, "> holds ",
                                 shown, ": it is a list of whole numbers"));
      }
      if (text_ != TextKind::kVcount) continue;
      if (digit) {
        in_number_ = true;
        number_ =
            std::min<uint64_t>(number_ * 10 + static_cast<uint64_t>(c - '0'), file_bytes_ + 1);
      } else {
        EndVcountNumber();
      }
    }
  }

  // After the whole file: what an accessor reads, against the array it reads from.
  absl::Status Finish() {
    for (const Accessor& a : accessors_) {
      auto array = arrays_.find(a.array_id);
      if (array == arrays_.end() || a.count == 0) continue;  // unresolved: assimp says so
      const uint64_t n = array->second.count;
      if (a.offset > n || a.count > (n - a.offset) / a.stride) {
        return Refuse(a.line,
                      absl::StrCat("<accessor> of source \"", Shown(a.source_id), "\" reads ",
                                   a.count, " x ", a.stride, " values from offset ", a.offset,
                                   " of array \"", Shown(a.array_id), "\", which holds ", n));
      }
    }
    for (const MeshInput& input : mesh_inputs_) {
      auto list = accessors_by_source_.find(input.source_id);
      if (list == accessors_by_source_.end()) continue;
      for (const size_t index : list->second) {
        const Accessor& a = accessors_[index];
        auto array = arrays_.find(a.array_id);
        if (array != arrays_.end() && !array->second.floats) {
          return Refuse(input.line,
                        absl::StrCat("<input semantic=\"", input.semantic, "\"> reads source \"",
                                     Shown(input.source_id), "\" of names (array \"",
                                     Shown(a.array_id), "\"), not numbers"));
        }
        if (input.semantic == "COLOR" && a.typed_size > 4) {
          return Refuse(input.line, absl::StrCat("<input semantic=\"COLOR\"> reads source \"",
                                                 Shown(input.source_id), "\" of ", a.typed_size,
                                                 " values per colour (at most 4: RGBA)"));
        }
      }
    }
    return absl::OkStatus();
  }

  struct Source {
    std::string id;
    size_t depth = 0;
  };
  enum class TextKind { kNone, kIndices, kVcount };

  XML_Parser parser_;
  const uint64_t file_bytes_;
  std::string error_;
  int error_line_ = 0;
  std::vector<std::string> open_;  // names of the open elements, outermost first
  std::vector<Mesh> meshes_;
  std::vector<Primitive> primitives_;
  std::vector<Source> sources_;
  std::optional<Accessor> accessor_;  // the open <accessor>, if any
  TextKind text_ = TextKind::kNone;
  uint64_t number_ = 0;
  bool in_number_ = false;
  std::unordered_map<std::string, int> id_lines_;
  std::unordered_map<std::string, Array> arrays_;
  std::vector<Accessor> accessors_;  // in the file's order, so the first fault is named
  std::unordered_map<std::string, std::vector<size_t>> accessors_by_source_;
  std::vector<MeshInput> mesh_inputs_;
};

}  // namespace

absl::Status PrecheckCollada(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return absl::NotFoundError("cannot open " + path);
  const auto bytes = static_cast<uint64_t>(in.tellg());
  in.seekg(0);
  Checker checker(bytes);
  return checker.Run(in);
}

}  // namespace covplan::internal
