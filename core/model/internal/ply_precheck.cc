#include "core/model/internal/ply_precheck.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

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

absl::Status Bad(const std::string& why) {
  return absl::InvalidArgumentError("not a readable PLY file: " + why);
}

}  // namespace

absl::Status PrecheckPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) return Bad("no 'ply' magic line");
  bool binary = false, have_format = false, ended = false;
  double min_body_bytes = 0, element_count = 0, element_bytes = 0;
  auto close_element = [&] { min_body_bytes += element_count * element_bytes; };
  for (int lines = 0; lines < 10000 && std::getline(in, line); ++lines) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream f(line);
    std::string key;
    f >> key;
    if (key == "format") {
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
      element_bytes = 0;
    } else if (key == "property") {
      std::string type;
      f >> type;
      if (type == "list") {
        std::string count_type, item_type;
        f >> count_type >> item_type;
        if (TypeSize(count_type) == 0 || TypeSize(item_type) == 0) return Bad("a bad list type");
        element_bytes += TypeSize(count_type);
      } else {
        if (TypeSize(type) == 0) return Bad("unknown property type '" + type + "'");
        element_bytes += TypeSize(type);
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
  if (!binary) return absl::OkStatus();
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
