#include "core/model/ifc_loader.h"

#include <google/protobuf/util/json_util.h>
#include <stdlib.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <unordered_set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/model/mesh_loader.h"
#include "core/util/byte_io.h"
#include "core/util/child_process.h"
#include "core/util/file_io.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;

constexpr char kMagic[] = "CPIFC001";

std::string ExporterPath() { return SharePath("COVPLAN_IFC_EXPORTER", "ifc/ifc_export.js"); }

// A fresh folder for the reader's output and captured streams; removed by the destructor.
class ScratchDir {
 public:
  ScratchDir() {
    std::error_code ec;
    std::string pattern = (fs::temp_directory_path(ec) / "covplan-ifc-XXXXXX").string();
    if (mkdtemp(pattern.data()) != nullptr) path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ec;
    if (!path_.empty()) fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string LastLine(const std::string& text) {
  std::string last;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    if (end > begin) last = text.substr(begin, end - begin);
    begin = end + 1;
  }
  return last;
}

}  // namespace

bool IsIfcPath(const std::string& path) { return FileExtension(path) == "ifc"; }

absl::StatusOr<IfcModel> DecodeIfcExport(const std::string& bytes) {
  const auto bad = [](const std::string& what) {
    return absl::DataLossError("the IFC reader's output is damaged: " + what);
  };
  if (bytes.size() < 8 || bytes.compare(0, 8, kMagic) != 0) return bad("no CPIFC001 header");
  ByteReader r(std::string_view(bytes).substr(8));
  std::string json;
  IfcModel m;
  if (!r.GetString(json)) return bad("truncated header");
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = true;
  if (auto s = google::protobuf::util::JsonStringToMessage(json, &m.header, options); !s.ok()) {
    return bad("header is not valid JSON: " + std::string(s.message()));
  }
  if (!r.GetVector(m.mesh.vertices) || !r.GetVector(m.mesh.triangles) ||
      !r.GetVector(m.mesh.triangle_element) || !r.AtEnd()) {
    return bad("truncated geometry");
  }
  if (m.mesh.triangle_element.size() != m.mesh.triangles.size()) {
    return bad("one element per triangle expected");
  }
  const size_t elements = m.header.elements_size();
  for (size_t t = 0; t < m.mesh.triangles.size(); ++t) {
    for (uint32_t v : m.mesh.triangles[t]) {
      if (v >= m.mesh.vertices.size()) return bad(absl::StrFormat("triangle %d: bad vertex", t));
    }
    if (m.mesh.triangle_element[t] >= elements) {
      return bad(absl::StrFormat("triangle %d: bad element", t));
    }
  }
  // GlobalIds name the elements; a file with a missing or repeated one (it happens) falls back
  // to the STEP line number, which is unique within the file.
  std::unordered_set<std::string> seen;
  for (auto& e : *m.header.mutable_elements()) {
    if (e.storey() >= m.header.storeys_size()) e.set_storey(-1);
    std::string key = e.global_id();
    if (key.empty() || !seen.insert(key).second) key = absl::StrCat("#", e.express_id());
    seen.insert(key);
    m.mesh.element_names.push_back(std::move(key));
  }
  return m;
}

absl::StatusOr<IfcModel> LoadIfc(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return absl::NotFoundError("model file not found: " + path);
  const uintmax_t size = fs::file_size(path, ec);
  if (ec || size == 0) return absl::InvalidArgumentError("model file is empty: " + path);
  ScratchDir scratch;
  if (scratch.path().empty()) return absl::InternalError("cannot create a temporary folder");
  const std::string out = scratch.path() + "/model.bin";
  const std::string exporter = ExporterPath();
  if (!fs::is_regular_file(exporter, ec)) {
    return absl::FailedPreconditionError(
        "the IFC reader " + exporter +
        " is missing (set COVPLAN_IFC_EXPORTER to covplan's core/model/ifc/ifc_export.js)");
  }
  const char* node_env = std::getenv("COVPLAN_NODE");
  const std::string node = node_env != nullptr && *node_env != '\0' ? node_env : "node";
  const double timeout_s = 60.0 + 30.0 * static_cast<double>(size) / 1e6;
  const ChildResult r =
      RunChild({node, exporter, fs::absolute(path).string(), out}, scratch.path(), timeout_s);
  const std::string prefix = "covplan-ifc: error: ";
  std::string why = LastLine(r.err);
  if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
  if (!r.started || r.exit_code == 127) {
    return absl::FailedPreconditionError(
        "reading IFC needs Node.js (" + node +
        ": not found; apt-get install nodejs) and web-ifc (npm ci in the covplan checkout)");
  }
  if (r.timed_out) {
    return absl::DeadlineExceededError(
        absl::StrFormat("cannot read model %s: web-ifc took longer than %.0f s", path, timeout_s));
  }
  if (r.signal != 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("cannot read model %s: web-ifc crashed on it (signal %d)", path, r.signal));
  }
  if (r.exit_code != 0) {
    if (why.find("web-ifc is not installed") != std::string::npos) {
      return absl::FailedPreconditionError(why);
    }
    return absl::InvalidArgumentError(
        "cannot read model " + path + ": " +
        (why.empty() ? absl::StrFormat("the IFC reader exited with code %d", r.exit_code) : why));
  }
  auto bytes = ReadFile(out);
  if (!bytes.ok()) return bytes.status();
  auto model = DecodeIfcExport(*bytes);
  if (!model.ok()) return model.status();
  if (model->mesh.triangles.empty()) {
    return absl::InvalidArgumentError("model " + path + " contains no triangles");
  }
  return model;
}

}  // namespace covplan
