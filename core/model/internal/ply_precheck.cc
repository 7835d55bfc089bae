#include "core/model/internal/ply_precheck.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "absl/strings/str_format.h"

namespace covplan::internal {
namespace {

// Byte sizes of PLY's scalar types (both the old and the sized names).
int TypeSize(const std::string& t) {
  static const std::map<std::string, int> kSizes = {
      {"char", 1},  {"uchar", 1},   {"int8", 1},   {"uint8", 1},  {"short", 2}, {"ushort", 2},
      {"int16", 2}, {"uint16", 2},  {"int", 4},    {"uint", 4},   {"int32", 4}, {"uint32", 4},
      {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
  auto it = kSizes.find(t);
  return it == kSizes.end() ? 0 : it->second;
}

// The largest list length a count of this type holds (PLY's list counts are unsigned in
// practice; the signed types' positive range is what a reader can take).
uint64_t MaxCount(const std::string& t) {
  static const std::map<std::string, uint64_t> kMax = {
      {"char", 127},      {"int8", 127},        {"uchar", 255},       {"uint8", 255},
      {"short", 32767},   {"int16", 32767},     {"ushort", 65535},    {"uint16", 65535},
      {"int", INT32_MAX}, {"int32", INT32_MAX}, {"uint", UINT32_MAX}, {"uint32", UINT32_MAX}};
  auto it = kMax.find(t);
  return it == kMax.end() ? 0 : it->second;
}

absl::Status Bad(const std::string& why) {
  return absl::InvalidArgumentError("not a readable PLY file: " + why);
}

struct Property {
  bool list = false;
  uint64_t max_count = 0;  // for a list: what its count type holds
};

struct Element {
  std::string name;
  double count = 0;
  std::vector<Property> properties;
};

// An unsigned decimal integer, nothing else.
bool ParseCount(const std::string& word, uint64_t* value) {
  if (word.empty() || word.size() > 19) return false;
  *value = 0;
  for (char c : word) {
    if (c < '0' || c > '9') return false;
    *value = *value * 10 + static_cast<uint64_t>(c - '0');
  }
  return true;
}

// ASCII PLY has one element per line. Assimp 5.2 reads on past the end of such a body, giving
// the missing elements the last line's words again, and takes a list's count as it is, beyond
// its count type: 135 bytes (2 lines for 1,088 elements, the first "079999925") made it allocate
// 7.7 GB (the ply fuzz target). So every element must have its line, every list count must fit
// its type, and the line must hold the values its properties name.
absl::Status CheckAsciiBody(std::istream& in, const std::vector<Element>& elements) {
  std::string line, word;
  int64_t line_number = 0;
  for (const Element& e : elements) {
    for (double i = 0; i < e.count; ++i) {
      bool got = false;
      while (std::getline(in, line)) {
        ++line_number;
        if (line.find_first_not_of(" \t\r") != std::string::npos) {
          got = true;
          break;
        }
      }
      if (!got) {
        return Bad(absl::StrFormat(
            "its header announces %.0f '%s' elements, the data ends after %.0f of them: it is "
            "cut off",
            e.count, e.name, i));
      }
      std::istringstream words(line);
      for (const Property& p : e.properties) {
        if (!(words >> word)) {
          return Bad(
              absl::StrFormat("data line %d ('%s' %.0f) has fewer values than its "
                              "properties",
                              line_number, e.name, i));
        }
        if (!p.list) continue;
        uint64_t n = 0;
        if (!ParseCount(word, &n) || n > p.max_count) {
          return Bad(
              absl::StrFormat("data line %d ('%s' %.0f): a list length '%s' its count "
                              "type cannot hold (at most %d)",
                              line_number, e.name, i, word.substr(0, 24), p.max_count));
        }
        for (uint64_t k = 0; k < n; ++k) {
          if (!(words >> word)) {
            return Bad(
                absl::StrFormat("data line %d ('%s' %.0f): a list of %d values has "
                                "only %d",
                                line_number, e.name, i, n, k));
          }
        }
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status PrecheckPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) return Bad("no 'ply' magic line");
  bool binary = false, have_format = false, ended = false;
  double min_body_bytes = 0, element_count = 0, element_bytes = 0;
  std::vector<Element> elements;
  auto close_element = [&] { min_body_bytes += element_count * element_bytes; };
  for (int lines = 0; lines < 10000 && std::getline(in, line); ++lines) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // Assimp splits header words at spaces and tabs only: "end_header" followed by a vertical
    // tab was a header line to this check's stream but not to assimp, which then read on for
    // ever (the ply fuzz target). A header is text: control characters are refused.
    for (unsigned char c : line) {
      if ((c < 0x20 && c != '\t') || c == 0x7f) {
        return Bad(absl::StrFormat("a header line with a control character (byte 0x%02x)", c));
      }
    }
    std::istringstream f(line);
    std::string key;
    f >> key;
    if (key == "format") {
      // Assimp goes by the first format line and this check would by the last: a fuzz input
      // with "ascii" first and "binary" later had its ASCII body unchecked, with faces of 19,995
      // vertices that kept assimp's triangulation busy for 2 minutes. One format line, then.
      if (have_format) return Bad("a second format line");
      std::string format;
      f >> format;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") {
        return Bad("unknown format '" + format + "'");
      }
      binary = format != "ascii";
      have_format = true;
    } else if (key == "element") {
      close_element();
      std::string name;
      element_count = -1;
      f >> name >> element_count;
      if (element_count < 0) return Bad("an element without a count");
      // Assimp takes the leading digits of a name it does not know as the element's count:
      // "element 5555555555face 272" made it allocate 92 GB (the ply fuzz target).
      if (name.empty() || (name[0] >= '0' && name[0] <= '9')) {
        return Bad("an element name starting with a digit ('" + name.substr(0, 24) + "')");
      }
      element_bytes = 0;
      elements.push_back({name, element_count, {}});
    } else if (key == "property") {
      if (elements.empty()) return Bad("a property before any element");
      std::string type;
      f >> type;
      if (type == "list") {
        std::string count_type, item_type;
        f >> count_type >> item_type;
        if (TypeSize(count_type) == 0 || TypeSize(item_type) == 0 || MaxCount(count_type) == 0) {
          return Bad("a bad list type");
        }
        element_bytes += TypeSize(count_type);
        elements.back().properties.push_back({true, MaxCount(count_type)});
      } else {
        if (TypeSize(type) == 0) return Bad("unknown property type '" + type + "'");
        element_bytes += TypeSize(type);
        elements.back().properties.push_back({});
      }
      // "property TYPE NAME" or "property list COUNT ITEM NAME", nothing more: a line with words
      // of the next one run into it sent assimp into minutes and gigabytes (CI's fuzz run).
      std::string name, extra;
      if (!(f >> name) || (f >> extra)) return Bad("a malformed property line '" + line + "'");
    } else if (key == "end_header") {
      close_element();
      ended = true;
      break;
    } else if (key != "comment" && key != "obj_info" && !key.empty()) {
      return Bad("unknown header line '" + key + "'");
    }
  }
  if (!have_format) return Bad("no format line");
  if (!ended) return Bad("the header does not end (no end_header): the file is cut off");
  if (!binary) return CheckAsciiBody(in, elements);
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  const auto header = static_cast<uintmax_t>(in.tellg());
  if (ec || !in || size < header) return Bad("cannot measure it");
  if (static_cast<double>(size - header) < min_body_bytes) {
    return Bad(absl::StrFormat(
        "its header announces at least %.0f bytes of data, the file has %d: it is cut off",
        min_body_bytes, size - header));
  }
  return absl::OkStatus();
}

}  // namespace covplan::internal
