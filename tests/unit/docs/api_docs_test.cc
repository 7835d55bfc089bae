// The docs against the code: docs/plan-options.md's tables name every field of PlanOptions and
// UploadHeader and nothing else, and the named values they allow are the ones the parsers take;
// docs/api.md's table of error reasons lists every reason the server answers with and no other.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/model/mesh_loader.h"
#include "core/route/tsp.h"
#include "core/viewpoints/set_cover.h"
#include "core/viewpoints/visibility.h"
#include "covplan/v1/bundle.pb.h"
#include "covplan/v1/plan.pb.h"
#include "covplan/v1/service.pb.h"

namespace covplan {
namespace {

std::string Read(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The `name`s in backticks of a string, in order.
std::vector<std::string> Backticked(const std::string& s) {
  std::vector<std::string> out;
  static const std::regex tick("`([^`]+)`");
  for (auto it = std::sregex_iterator(s.begin(), s.end(), tick); it != std::sregex_iterator();
       ++it) {
    out.push_back((*it)[1]);
  }
  return out;
}

// The rows of the table under `## heading`: field name (the first cell's backticked word) ->
// the row's cells.
std::map<std::string, std::vector<std::string>> Table(const std::string& doc,
                                                      const std::string& heading) {
  std::map<std::string, std::vector<std::string>> rows;
  const size_t start = doc.find("\n## " + heading + "\n");
  EXPECT_NE(start, std::string::npos) << heading;
  if (start == std::string::npos) return rows;
  const size_t end = doc.find("\n## ", start + 4);
  std::istringstream lines(doc.substr(start, end == std::string::npos ? end : end - start));
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    for (size_t at = 1; at < line.size();) {
      const size_t next = line.find(" | ", at);
      cells.push_back(line.substr(at, next == std::string::npos ? std::string::npos : next - at));
      if (next == std::string::npos) break;
      at = next + 3;
    }
    const auto names = Backticked(cells[0]);
    if (!names.empty()) rows[names[0]] = cells;
  }
  return rows;
}

std::set<std::string> Fields(const google::protobuf::Descriptor* d) {
  std::set<std::string> out;
  for (int i = 0; i < d->field_count(); ++i) out.insert(d->field(i)->name());
  return out;
}

std::set<std::string> Keys(const std::map<std::string, std::vector<std::string>>& m) {
  std::set<std::string> out;
  for (const auto& [k, v] : m) out.insert(k);
  return out;
}

const std::string kDocs = std::string(COVPLAN_SOURCE_DATA_DIR) + "/../docs";
const std::string kServer = std::string(COVPLAN_SOURCE_DATA_DIR) + "/../server";

TEST(ApiDocs, PlanOptionsTableNamesEveryFieldAndTheValuesTheParsersTake) {
  const auto rows = Table(Read(kDocs + "/plan-options.md"), "PlanOptions");
  EXPECT_EQ(Keys(rows), Fields(v1::PlanOptions::descriptor()));
  auto allowed = [&](const std::string& field) {
    return rows.count(field) ? Backticked(rows.at(field)[1]) : std::vector<std::string>{};
  };
  ASSERT_FALSE(allowed("selector").empty());
  for (const auto& s : allowed("selector")) EXPECT_TRUE(ParseSelector(s).ok()) << s;
  ASSERT_FALSE(allowed("tsp").empty());
  for (const auto& t : allowed("tsp")) EXPECT_TRUE(ParseTspSolver(t).ok()) << t;
  // Every check, and only checks.
  const std::vector<std::string> listed = allowed("checks");
  const std::set<std::string> checks(listed.begin(), listed.end());
  EXPECT_EQ(checks.size(), static_cast<size_t>(kCheckCount));
  for (const auto& c : checks) EXPECT_TRUE(ParseCheck(c).ok()) << c;
  EXPECT_FALSE(ParseSelector("best").ok());  // the parsers refuse what is not listed
}

TEST(ApiDocs, UploadHeaderTableNamesEveryFieldAndEveryFormat) {
  const auto rows = Table(Read(kDocs + "/plan-options.md"), "UploadHeader");
  EXPECT_EQ(Keys(rows), Fields(v1::UploadHeader::descriptor()));
  ASSERT_TRUE(rows.count("doors"));
  for (const auto& d : Backticked(rows.at("doors")[1])) {
    v1::DoorMode mode;
    EXPECT_TRUE(v1::DoorMode_Parse(d, &mode)) << d;
  }
  ASSERT_TRUE(rows.count("file_name"));
  int formats = 0;
  for (const auto& ext : Backticked(rows.at("file_name")[1])) {
    EXPECT_TRUE(IsSupportedFormat("model" + ext)) << ext;
    ++formats;
  }
  EXPECT_EQ(formats, 8);  // mesh_loader.cc's kSupported
}

TEST(ApiDocs, ErrorReasonsTableListsEveryReasonTheServerAnswersWith) {
  const std::string api = Read(kDocs + "/api.md");
  const size_t start = api.find("| reason | code | when |");
  ASSERT_NE(start, std::string::npos);
  std::set<std::string> documented;
  std::istringstream lines(api.substr(start));
  std::string header;
  std::getline(lines, header);
  for (std::string line; std::getline(lines, line) && line.rfind("|", 0) == 0;) {
    const std::string first = line.substr(1, line.find(" | ", 1));
    for (const auto& r : Backticked(first)) documented.insert(r);
  }
  // Reasons are the UPPER_SNAKE_CASE string literals of the server's sources, but for gRPC's
  // code names (reasons of errors without one of their own, and log words), SQL and a token's
  // state in the token list.
  std::set<std::string> not_reasons = {"ROLLBACK", "COMMIT", "BEGIN", "REVOKED"};
  for (int code = 0; code <= static_cast<int>(absl::StatusCode::kUnauthenticated); ++code) {
    not_reasons.insert(absl::StatusCodeToString(static_cast<absl::StatusCode>(code)));
  }
  std::set<std::string> used;
  static const std::regex literal("\"([A-Z][A-Z0-9_]{3,})\"");
  for (const auto& entry : std::filesystem::directory_iterator(kServer)) {
    if (entry.path().extension() != ".cc") continue;
    const std::string src = Read(entry.path().string());
    for (auto it = std::sregex_iterator(src.begin(), src.end(), literal);
         it != std::sregex_iterator(); ++it) {
      const std::string r = (*it)[1];
      if (!not_reasons.count(r) && r.rfind("COVPLAN_", 0) != 0) used.insert(r);
    }
  }
  EXPECT_GT(used.size(), 30u);
  EXPECT_EQ(documented, used);
}

}  // namespace
}  // namespace covplan
