#include "core/model/internal/bundle_codec.h"

#include <octomap/OcTree.h>

#include <sstream>

#include "absl/strings/str_format.h"
#include "core/util/byte_io.h"

namespace covplan::internal {
namespace {

constexpr uint32_t kMeshMagic = 0x4d534343;    // "CCSM"
constexpr uint32_t kTargetMagic = 0x54534343;  // "CCST"

}  // namespace

std::string SerializeMesh(const TriangleMesh& mesh) {
  ByteWriter w;
  w.Put(kMeshMagic);
  w.Put(kBundleFormatVersion);
  w.PutVector(mesh.vertices);
  w.PutVector(mesh.triangles);
  w.PutVector(mesh.triangle_element);
  w.Put<uint64_t>(mesh.element_names.size());
  for (const auto& n : mesh.element_names) w.PutString(n);
  return std::move(w.bytes());
}

absl::Status DeserializeMesh(const std::string& bytes, TriangleMesh& mesh) {
  ByteReader r(bytes);
  uint32_t magic = 0, version = 0;
  uint64_t names = 0;
  if (!r.Get(magic) || magic != kMeshMagic || !r.Get(version) || version != kBundleFormatVersion ||
      !r.GetVector(mesh.vertices) || !r.GetVector(mesh.triangles) ||
      !r.GetVector(mesh.triangle_element) || !r.Get(names) || names > bytes.size()) {
    return absl::DataLossError("mesh.bin is truncated or not a covplan mesh");
  }
  mesh.element_names.resize(names);
  for (auto& n : mesh.element_names) {
    if (!r.GetString(n)) return absl::DataLossError("mesh.bin is truncated");
  }
  if (!r.AtEnd() || mesh.triangle_element.size() != mesh.triangles.size()) {
    return absl::DataLossError("mesh.bin is inconsistent");
  }
  for (const auto& t : mesh.triangles) {
    for (uint32_t i : t) {
      if (i >= mesh.vertices.size()) return absl::DataLossError("mesh.bin has a bad index");
    }
  }
  for (uint32_t e : mesh.triangle_element) {
    if (e >= mesh.element_names.size()) return absl::DataLossError("mesh.bin has a bad element");
  }
  return absl::OkStatus();
}

std::string SerializeTargets(const ModelBundle& b) {
  ByteWriter w;
  w.Put(kTargetMagic);
  w.Put(kBundleFormatVersion);
  w.PutVector(b.targets);
  w.Put<uint64_t>(b.storeys.size());
  for (const StoreyLevel& s : b.storeys) {
    w.Put(s.height_m);
    w.Put(s.floor_area_m2);
    w.Put(s.walkable_area_m2);
    w.PutString(s.name);
    w.PutString(s.global_id);
  }
  w.Put<uint64_t>(b.target_element_names.size());
  for (const auto& n : b.target_element_names) w.PutString(n);
  return std::move(w.bytes());
}

absl::Status DeserializeTargets(const std::string& bytes, ModelBundle& b) {
  ByteReader r(bytes);
  uint32_t magic = 0, version = 0;
  uint64_t names = 0, storeys = 0;
  const auto damaged = [] {
    return absl::DataLossError("targets.bin is truncated or not a covplan target set");
  };
  if (!r.Get(magic) || magic != kTargetMagic || !r.Get(version) ||
      version != kBundleFormatVersion || !r.GetVector(b.targets) || !r.Get(storeys) ||
      storeys > bytes.size()) {
    return damaged();
  }
  b.storeys.resize(storeys);
  for (StoreyLevel& s : b.storeys) {
    if (!r.Get(s.height_m) || !r.Get(s.floor_area_m2) || !r.Get(s.walkable_area_m2) ||
        !r.GetString(s.name) || !r.GetString(s.global_id)) {
      return damaged();
    }
  }
  if (!r.Get(names) || names > bytes.size()) return damaged();
  b.target_element_names.resize(names);
  for (auto& n : b.target_element_names) {
    if (!r.GetString(n)) return absl::DataLossError("targets.bin is truncated");
  }
  if (!r.AtEnd()) return absl::DataLossError("targets.bin has trailing bytes");
  return absl::OkStatus();
}

// The OctoMap .bt format (header lines, then the tree's binary data), written and parsed here
// rather than by OcTree::writeBinary/readBinary: Debian's OctoMap is built with its debug output
// on and those print to stdout/stderr, which a library must not do (stdout may carry --json).
std::string SerializeOctree(const octomap::OcTree& tree) {
  std::ostringstream s;
  s << "# Octomap OcTree binary file\n# written by covplan\n";
  s << "id " << tree.getTreeType() << "\nsize " << tree.size() << "\nres "
    << absl::StrFormat("%.17g", tree.getResolution()) << "\ndata\n";
  tree.writeBinaryData(s);
  return std::move(s).str();
}

absl::StatusOr<std::unique_ptr<octomap::OcTree>> DeserializeOctree(const std::string& bytes) {
  std::istringstream s(bytes);
  std::string line;
  std::getline(s, line);
  if (line.rfind("# Octomap OcTree binary file", 0) != 0) {
    return absl::DataLossError("occupancy.bt is not an OctoMap binary file");
  }
  double resolution = 0;
  std::string id;
  while (std::getline(s, line) && line != "data") {
    std::istringstream fields(line);
    std::string key;
    fields >> key;
    if (key == "res") fields >> resolution;
    if (key == "id") fields >> id;
  }
  if (line != "data" || id != "OcTree" || !(resolution > 0)) {
    return absl::DataLossError("occupancy.bt has a bad header");
  }
  auto tree = std::make_unique<octomap::OcTree>(resolution);
  tree->readBinaryData(s);
  if (!s) return absl::DataLossError("occupancy.bt is truncated");
  return tree;
}

}  // namespace covplan::internal
