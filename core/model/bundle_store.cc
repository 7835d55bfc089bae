#include "core/model/bundle_store.h"

#include <google/protobuf/util/json_util.h>
#include <octomap/OcTree.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <sstream>

#include "absl/strings/str_format.h"
#include "core/util/byte_io.h"
#include "core/util/file_io.h"
#include "core/util/sha256.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;
constexpr uint32_t kMeshMagic = 0x4d534343;    // "CCSM"
constexpr uint32_t kTargetMagic = 0x54534343;  // "CCST"
constexpr char kManifest[] = "manifest.json";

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
  w.PutVector(b.storeys);
  w.Put<uint64_t>(b.target_element_names.size());
  for (const auto& n : b.target_element_names) w.PutString(n);
  return std::move(w.bytes());
}

absl::Status DeserializeTargets(const std::string& bytes, ModelBundle& b) {
  ByteReader r(bytes);
  uint32_t magic = 0, version = 0;
  uint64_t names = 0;
  if (!r.Get(magic) || magic != kTargetMagic || !r.Get(version) ||
      version != kBundleFormatVersion || !r.GetVector(b.targets) || !r.GetVector(b.storeys) ||
      !r.Get(names) || names > bytes.size()) {
    return absl::DataLossError("targets.bin is truncated or not a covplan target set");
  }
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

}  // namespace

std::string ManifestJson(const v1::BundleManifest& manifest) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(manifest, &json, options);
  return json;
}

absl::Status SaveBundle(ModelBundle& b, const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    return absl::UnavailableError("cannot create bundle directory " + dir + ": " + ec.message());
  const std::pair<std::string, std::string> files[] = {
      {"mesh.bin", SerializeMesh(b.mesh)},
      {"targets.bin", SerializeTargets(b)},
      {"occupancy.bt", SerializeOctree(*b.occupancy)},
      {"distance_field.bin", b.distance_field.Serialize()},
      {"navmesh.bin", b.navmesh->Serialize()},
  };
  b.manifest.clear_files();
  for (const auto& [name, bytes] : files) {
    if (auto s = WriteFileAtomic((fs::path(dir) / name).string(), bytes); !s.ok()) return s;
    auto* f = b.manifest.add_files();
    f->set_name(name);
    f->set_sha256(Sha256Hex(bytes));
    f->set_bytes(bytes.size());
  }
  return WriteFileAtomic((fs::path(dir) / kManifest).string(), ManifestJson(b.manifest));
}

absl::StatusOr<ModelBundle> LoadBundle(const std::string& dir, const std::string& expected_key) {
  auto json = ReadFile((fs::path(dir) / kManifest).string());
  if (!json.ok()) return absl::NotFoundError("no bundle manifest in " + dir);
  ModelBundle b;
  if (!google::protobuf::util::JsonStringToMessage(*json, &b.manifest).ok()) {
    return absl::DataLossError("bundle manifest in " + dir + " is not valid JSON");
  }
  if (b.manifest.format_version() != kBundleFormatVersion) {
    return absl::FailedPreconditionError(
        absl::StrFormat("bundle in %s has format version %d, this covplan reads %d", dir,
                        b.manifest.format_version(), kBundleFormatVersion));
  }
  if (!expected_key.empty() && b.manifest.key() != expected_key) {
    return absl::FailedPreconditionError("bundle in " + dir +
                                         " belongs to another model or "
                                         "other conversion parameters (key mismatch)");
  }
  std::map<std::string, std::string> contents;
  for (const auto& f : b.manifest.files()) {
    auto bytes = ReadFile((fs::path(dir) / f.name()).string());
    if (!bytes.ok()) return absl::DataLossError("bundle file missing: " + f.name());
    if (bytes->size() != f.bytes() || Sha256Hex(*bytes) != f.sha256()) {
      return absl::DataLossError("bundle file " + f.name() + " in " + dir +
                                 " does not match its checksum (corrupt)");
    }
    contents[f.name()] = std::move(*bytes);
  }
  for (const char* name :
       {"mesh.bin", "targets.bin", "occupancy.bt", "distance_field.bin", "navmesh.bin"}) {
    if (!contents.count(name)) return absl::DataLossError(std::string("bundle lacks ") + name);
  }
  if (auto s = DeserializeMesh(contents["mesh.bin"], b.mesh); !s.ok()) return s;
  if (auto s = DeserializeTargets(contents["targets.bin"], b); !s.ok()) return s;
  auto octree = DeserializeOctree(contents["occupancy.bt"]);
  if (!octree.ok()) return octree.status();
  b.occupancy = std::move(*octree);
  auto field = DistanceField::Deserialize(contents["distance_field.bin"]);
  if (!field.ok()) return field.status();
  b.distance_field = std::move(*field);
  auto nav = NavMesh::Deserialize(contents["navmesh.bin"]);
  if (!nav.ok()) return nav.status();
  b.navmesh = std::move(*nav);
  auto rays = RayScene::Build(b.mesh);
  if (!rays.ok()) return rays.status();
  b.rays = std::move(*rays);
  return b;
}

absl::StatusOr<CachedBundle> LoadOrConvert(const std::string& model_path,
                                           const v1::ConversionParams& params,
                                           const std::string& cache_root, Context& ctx,
                                           const ConversionLimits& limits) {
  auto key = BundleKey(model_path, params);
  if (!key.ok()) return key.status();
  CachedBundle out;
  out.dir = (fs::path(cache_root) / *key).string();
  std::error_code ec;
  if (fs::exists(fs::path(out.dir) / kManifest, ec)) {
    ctx.StartTimer("cache_load");
    auto loaded = LoadBundle(out.dir, *key);
    ctx.StopTimer("cache_load");
    if (loaded.ok()) {
      out.bundle = std::move(*loaded);
      out.cache_hit = true;
      return out;
    }
    ctx.Warn("cached bundle " + out.dir + " is unusable (" +
             std::string(loaded.status().message()) + "); converting again");
  }
  auto converted = ConvertModel(model_path, params, ctx, limits);
  if (!converted.ok()) return converted.status();
  out.bundle = std::move(*converted);
  // Build beside the final place, then swap in, so a crash never leaves half a bundle there.
  const std::string tmp = out.dir + ".tmp." + std::to_string(::getpid());
  fs::remove_all(tmp, ec);
  if (auto s = SaveBundle(out.bundle, tmp); !s.ok()) return s;
  fs::remove_all(out.dir, ec);
  fs::rename(tmp, out.dir, ec);
  if (ec) return absl::UnavailableError("cannot move bundle into " + out.dir + ": " + ec.message());
  return out;
}

}  // namespace covplan
