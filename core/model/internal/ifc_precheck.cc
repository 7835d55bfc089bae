#include "core/model/internal/ifc_precheck.h"

#include <fstream>
#include <string_view>

namespace covplan::internal {
namespace {

std::string_view Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last + 1 - first);
}

// After the keyword: "(" then "(" then ")" with any spaces between, i.e. an empty first list.
bool FirstSchemaListIsEmpty(std::string_view args) {
  int opened = 0;
  for (char c : args) {
    if (c == ' ' || c == '\t') continue;
    if (opened < 2 && c == '(') {
      ++opened;
    } else {
      return opened == 2 && c == ')';
    }
  }
  return false;
}

}  // namespace

absl::Status PrecheckIfc(const std::string& path) {
  static constexpr std::string_view kSchema = "FILE_SCHEMA";
  std::ifstream in(path, std::ios::binary);
  std::string line;
  // Assimp's LineSplitter ends a line at '\n' or '\r'; getline ends at '\n' and Trim drops '\r'.
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string_view s = Trim(line);
    if (s == "DATA;") break;
    if (s.substr(0, kSchema.size()) == kSchema &&
        FirstSchemaListIsEmpty(s.substr(kSchema.size()))) {
      return absl::InvalidArgumentError("not a readable IFC file: line " + std::to_string(number) +
                                        ": FILE_SCHEMA names no schema (an empty list)");
    }
  }
  return absl::OkStatus();
}

}  // namespace covplan::internal
