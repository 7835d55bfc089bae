#include "core/model/internal/fbx_precheck.h"

#include <cstdint>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/strings/str_format.h"

namespace covplan::internal {
namespace {

// What the check needs of a file: its Model ids, its connections (child, parent), and the element
// shapes assimp trips over.
struct ObjectGraph {
  std::set<int64_t> models;
  std::vector<std::pair<int64_t, int64_t>> connections;
  // A Geometry's "Layer" element without a value: assimp reads the layer's index as its first
  // token without looking whether there is one (a null read, the fbx fuzz target).
  bool layer_without_index = false;
  // A Model property of a type assimp's node metadata has no case for: it ends in ai_assert(false)
  // and aborts (SetupNodeMetadata in FBXConverter.cpp; "KTime" found by the fbx fuzz target).
  std::string unreadable_property;
};

bool TypeAssimpCannotKeep(std::string_view type) {
  return type == "KTime" || type == "ColorAndAlpha";
}

std::string_view Unquoted(std::string_view v) {
  if (v.size() >= 2 && v.front() == '"' && v.back() == '"') return v.substr(1, v.size() - 2);
  return v;
}

bool ParseId(std::string_view text, int64_t* id) {
  if (!text.empty() && text.front() == '"') return false;
  bool negative = false;
  if (!text.empty() && (text.front() == '-' || text.front() == '+')) {
    negative = text.front() == '-';
    text.remove_prefix(1);
  }
  if (text.empty() || text.size() > 18) return false;
  int64_t value = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
    value = value * 10 + (c - '0');
  }
  *id = negative ? -value : value;
  return true;
}

// ASCII FBX, tokenised as assimp's FBXTokenizer.cpp does: keys ("Name:"), data words or quoted
// strings separated by commas, scopes in braces, ';' comments. An element's values run to the
// next key or brace. False if the text does not tokenise (left to assimp).
bool ReadAscii(std::string_view text, ObjectGraph* graph) {
  std::vector<std::string_view> scopes;
  std::string_view key;
  std::vector<std::string_view> values;
  bool in_element = false;
  auto finish = [&] {
    if (!in_element) return;
    in_element = false;
    if (scopes.size() == 2 && scopes[0] == "Objects" && scopes[1] == "Geometry" && key == "Layer" &&
        values.empty()) {
      graph->layer_without_index = true;
    }
    if (scopes.size() == 3 && scopes[0] == "Objects" && scopes[1] == "Model" &&
        scopes[2] == "Properties70" && key == "P" && values.size() >= 2 &&
        TypeAssimpCannotKeep(Unquoted(values[1]))) {
      graph->unreadable_property =
          std::string(Unquoted(values[0])) + "' of type " + std::string(Unquoted(values[1]));
    }
    if (scopes.size() != 1) return;
    int64_t a = 0, b = 0;
    if (scopes[0] == "Objects" && key == "Model" && !values.empty() && ParseId(values[0], &a)) {
      graph->models.insert(a);
    } else if (scopes[0] == "Connections" && key == "C" && values.size() >= 3 &&
               ParseId(values[1], &a) && ParseId(values[2], &b)) {
      graph->connections.emplace_back(a, b);
    }
  };
  size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == ',') {
      ++i;
    } else if (c == ';') {
      const size_t eol = text.find('\n', i);
      i = eol == std::string_view::npos ? text.size() : eol + 1;
    } else if (c == '{') {
      finish();
      if (key.empty()) return false;
      scopes.push_back(key);
      key = {};
      ++i;
    } else if (c == '}') {
      finish();
      // A '}' at the top level ends assimp's root scope: it reads no further, nor does this.
      if (scopes.empty()) return true;
      scopes.pop_back();
      key = {};
      ++i;
    } else if (c == '"') {
      const size_t close = text.find('"', i + 1);
      if (close == std::string_view::npos) return false;
      if (in_element) values.push_back(text.substr(i, close + 1 - i));
      i = close + 1;
    } else {
      size_t j = i;
      // (Not strchr: it finds the terminating NUL, and a NUL byte in the file then ended
      // no word, so the loop never moved on: a 4-byte fuzz input hung it.)
      static constexpr std::string_view kDelimiters = " \t\r\n,{};\"";
      while (j < text.size() && kDelimiters.find(text[j]) == std::string_view::npos) {
        if (text[j++] == ':') break;  // a key ends at its colon, as in assimp: "Layer:Vertices:"
      }
      std::string_view word = text.substr(i, j - i);
      i = j;
      if (word.size() > 1 && word.back() == ':') {
        finish();
        key = word.substr(0, word.size() - 1);
        values.clear();
        in_element = true;
      } else if (in_element) {
        values.push_back(word);
      }
    }
  }
  finish();
  return scopes.empty();  // else assimp stops at "unexpected end of file"
}

// Binary FBX: a 27-byte header (magic, 0x1A 0x00, version), then node records: end offset,
// property count and property bytes (64-bit from version 7500, 32-bit before), a name, the
// properties, nested records closed by an all-zero record.
class BinaryReader {
 public:
  explicit BinaryReader(std::string_view bytes) : b_(bytes) {}

  bool Read(ObjectGraph* graph) {
    if (b_.size() < 27) return false;
    wide_ = U32(23) >= 7500;
    size_t at = 27;
    Record r;
    while (Next(at, b_.size(), &r)) {
      if (r.name == "Objects" || r.name == "Connections") {
        size_t child_at = r.children;
        Record c;
        while (Next(child_at, r.end, &c)) {
          std::vector<Prop> props;
          if (!Properties(c, 3, &props)) return false;
          if (r.name == "Objects" && c.name == "Model" && !props.empty() && props[0].type == 'L') {
            graph->models.insert(props[0].value);
            if (!ReadModelProperties(c, graph)) return false;
          } else if (r.name == "Connections" && c.name == "C" && props.size() >= 3 &&
                     props[1].type == 'L' && props[2].type == 'L') {
            graph->connections.emplace_back(props[1].value, props[2].value);
          } else if (r.name == "Objects" && c.name == "Geometry") {
            size_t layer_at = c.children;
            Record layer;
            while (Next(layer_at, c.end, &layer)) {
              if (layer.name == "Layer" && layer.property_count == 0) {
                graph->layer_without_index = true;
              }
              layer_at = layer.end;
            }
          }
          child_at = c.end;
        }
      }
      at = r.end;
    }
    return true;
  }

 private:
  struct Prop {
    char type = 0;
    int64_t value = 0;      // for 'L' and 'I'
    std::string_view text;  // for 'S'
  };

  struct Record {
    size_t end = 0, properties = 0, property_count = 0, children = 0;
    std::string_view name;
  };

  uint64_t U32(size_t at) const {
    uint32_t v;
    std::memcpy(&v, b_.data() + at, 4);
    return v;
  }
  uint64_t U64(size_t at) const {
    uint64_t v;
    std::memcpy(&v, b_.data() + at, 8);
    return v;
  }

  // The record at `at`, inside [at, limit). False at the closing all-zero record or when the
  // record does not fit.
  bool Next(size_t at, size_t limit, Record* r) const {
    const size_t field = wide_ ? 8 : 4, head = 3 * field + 1;
    if (at > limit || limit - at < head) return false;
    auto field_at = [&](int k) { return wide_ ? U64(at + k * field) : U32(at + k * field); };
    const uint64_t end = field_at(0), count = field_at(1), bytes = field_at(2);
    const size_t name_length = static_cast<unsigned char>(b_[at + 3 * field]);
    if (end == 0 || end > limit || end <= at) return false;
    const uint64_t properties = at + head + name_length;
    if (properties > end || bytes > end - properties) return false;
    r->end = end;
    r->name = b_.substr(at + head, name_length);
    r->properties = properties;
    r->property_count = count;
    r->children = properties + bytes;
    return true;
  }

  // A Model's Properties70: each "P" record's name and type strings.
  bool ReadModelProperties(const Record& model, ObjectGraph* graph) const {
    size_t at = model.children;
    Record table;
    while (Next(at, model.end, &table)) {
      if (table.name == "Properties70") {
        size_t p_at = table.children;
        Record p;
        while (Next(p_at, table.end, &p)) {
          std::vector<Prop> props;
          if (!Properties(p, 2, &props)) return false;
          if (p.name == "P" && props.size() == 2 && props[1].type == 'S' &&
              TypeAssimpCannotKeep(props[1].text)) {
            graph->unreadable_property =
                std::string(props[0].text) + "' of type " + std::string(props[1].text);
          }
          p_at = p.end;
        }
      }
      at = table.end;
    }
    return true;
  }

  // The first `want` properties of `r`: integers and strings as they are, anything else as 0.
  bool Properties(const Record& r, size_t want, std::vector<Prop>* out) const {
    size_t at = r.properties;
    const size_t end = r.children;
    for (size_t k = 0; k < r.property_count && out->size() < want; ++k) {
      if (at >= end) return false;
      const char type = b_[at++];
      size_t size = 0;
      switch (type) {
        case 'C':
          size = 1;
          break;
        case 'Y':
          size = 2;
          break;
        case 'I':
        case 'F':
          size = 4;
          break;
        case 'D':
        case 'L':
          size = 8;
          break;
        case 'S':
        case 'R':
          if (end - at < 4) return false;
          size = 4 + U32(at);
          break;
        case 'f':
        case 'd':
        case 'l':
        case 'i':
        case 'b':
          if (end - at < 12) return false;
          size = 12 + U32(at + 8);  // length, encoding, compressed length, data
          break;
        default:
          return false;
      }
      if (size > end - at) return false;
      Prop prop;
      prop.type = type;
      if (type == 'L') prop.value = static_cast<int64_t>(U64(at));
      if (type == 'I') prop.value = static_cast<int32_t>(U32(at));
      if (type == 'S') prop.text = b_.substr(at + 4, size - 4);
      out->push_back(prop);
      at += size;
    }
    return true;
  }

  std::string_view b_;
  bool wide_ = false;
};

// A Model reachable from itself along child -> parent connections between Models, if any
// (iterative depth-first search: the graph comes from the file).
bool FindCycle(const ObjectGraph& g, int64_t* model) {
  std::map<int64_t, std::vector<int64_t>> parents;
  for (const auto& [child, parent] : g.connections) {
    if (g.models.count(child) != 0 && g.models.count(parent) != 0) {
      parents[child].push_back(parent);
    }
  }
  std::map<int64_t, int> state;  // 1: on the current path, 2: done
  for (const auto& [start, unused] : parents) {
    if (state[start] != 0) continue;
    std::vector<std::pair<int64_t, size_t>> path = {{start, 0}};
    state[start] = 1;
    while (!path.empty()) {
      auto& [node, next] = path.back();
      const auto it = parents.find(node);
      if (it == parents.end() || next == it->second.size()) {
        state[node] = 2;
        path.pop_back();
        continue;
      }
      const int64_t up = it->second[next++];
      if (state[up] == 1) {
        *model = up;
        return true;
      }
      if (state[up] == 0) {
        state[up] = 1;
        path.emplace_back(up, 0);
      }
    }
  }
  return false;
}

}  // namespace

absl::Status PrecheckFbx(const std::string& bytes) {
  static constexpr char kBinaryMagic[] = "Kaydara FBX Binary  ";
  ObjectGraph graph;
  const bool parsed = bytes.compare(0, sizeof(kBinaryMagic) - 1, kBinaryMagic) == 0
                          ? BinaryReader(bytes).Read(&graph)
                          : ReadAscii(bytes, &graph);
  int64_t model = 0;
  if (parsed && !graph.unreadable_property.empty()) {
    return absl::InvalidArgumentError("not a readable FBX file: a Model has a property '" +
                                      graph.unreadable_property +
                                      ", which assimp 5.2 cannot convert (it aborts)");
  }
  if (parsed && graph.layer_without_index) {
    return absl::InvalidArgumentError(
        "not a readable FBX file: a Geometry has a Layer without its index (no value)");
  }
  if (parsed && FindCycle(graph, &model)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "not a readable FBX file: Model %d is its own ancestor (its connections form a cycle)",
        model));
  }
  return absl::OkStatus();
}

}  // namespace covplan::internal
