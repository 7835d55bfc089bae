#include "core/model/bundle_store.h"

#include <google/protobuf/util/json_util.h>
#include <octomap/OcTree.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <sstream>

#include "absl/strings/str_format.h"
#include "core/model/internal/bundle_codec.h"
#include "core/util/file_io.h"
#include "core/util/sha256.h"
#include "core/util/stages.h"

namespace covplan {
namespace {

namespace fs = std::filesystem;
constexpr char kManifest[] = "manifest.json";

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
      {"mesh.bin", internal::SerializeMesh(b.mesh)},
      {"targets.bin", internal::SerializeTargets(b)},
      {"occupancy.bt", internal::SerializeOctree(*b.occupancy)},
      {"distance_field.bin", b.distance_field.Serialize()},
      {"navmesh.bin", b.navmesh->Serialize()},
      {"nav_layers.bin", b.nav_layers->Serialize()},
      {"nav_floors.bin", internal::SerializeMesh(b.nav_floors)},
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
  if (auto s = internal::DeserializeMesh(contents["mesh.bin"], b.mesh); !s.ok()) return s;
  // Bundles of covplan before model-stage revision 4 have no execution layers nor navigation
  // floors: they load without (ModelBundle.nav_layers stays null).
  if (contents.count("nav_floors.bin")) {
    if (auto s = internal::DeserializeMesh(contents["nav_floors.bin"], b.nav_floors); !s.ok()) {
      return s;
    }
  }
  if (auto s = internal::DeserializeTargets(contents["targets.bin"], b); !s.ok()) return s;
  auto octree = internal::DeserializeOctree(contents["occupancy.bt"]);
  if (!octree.ok()) return octree.status();
  b.occupancy = std::move(*octree);
  auto field = DistanceField::Deserialize(contents["distance_field.bin"]);
  if (!field.ok()) return field.status();
  b.distance_field = std::move(*field);
  auto nav = NavMesh::Deserialize(contents["navmesh.bin"]);
  if (!nav.ok()) return nav.status();
  b.navmesh = std::move(*nav);
  if (contents.count("nav_layers.bin")) {
    auto layers = NavLayers::Deserialize(contents["nav_layers.bin"]);
    if (!layers.ok()) return layers.status();
    b.nav_layers = *std::move(layers);
  }
  auto rays = RayScene::Build(b.mesh);
  if (!rays.ok()) return rays.status();
  b.rays = std::move(*rays);
  return b;
}

absl::StatusOr<CachedBundle> LoadCached(const std::string& key, const std::string& cache_root,
                                        Context& ctx) {
  CachedBundle out;
  out.dir = (fs::path(cache_root) / key).string();
  std::error_code ec;
  if (!fs::exists(fs::path(out.dir) / kManifest, ec)) {
    return absl::NotFoundError("no cached bundle " + out.dir);
  }
  ctx.StartTimer(stages::kCacheLoad);
  auto loaded = LoadBundle(out.dir, key);
  ctx.StopTimer(stages::kCacheLoad);
  if (!loaded.ok()) return loaded.status();
  out.bundle = std::move(*loaded);
  out.cache_hit = true;
  return out;
}

absl::StatusOr<CachedBundle> LoadOrConvert(const std::string& model_path,
                                           const v1::ConversionParams& params,
                                           const std::string& cache_root, Context& ctx,
                                           const ConversionLimits& limits,
                                           const std::string& model_sha256) {
  auto digest = DigestConversion(model_path, params, model_sha256);
  if (!digest.ok()) return digest.status();
  auto cached = LoadCached(digest->key, cache_root, ctx);
  if (cached.ok()) return cached;
  if (!absl::IsNotFound(cached.status())) {
    ctx.Warn("cached bundle " + (fs::path(cache_root) / digest->key).string() + " is unusable (" +
             std::string(cached.status().message()) + "); converting again");
  }
  return ConvertIntoCache(model_path, *digest, params, cache_root, ctx, limits);
}

absl::StatusOr<CachedBundle> ConvertIntoCache(const std::string& model_path,
                                              const ConversionDigest& digest,
                                              const v1::ConversionParams& params,
                                              const std::string& cache_root, Context& ctx,
                                              const ConversionLimits& limits) {
  CachedBundle out;
  out.dir = (fs::path(cache_root) / digest.key).string();
  std::error_code ec;
  auto converted = ConvertModel(model_path, digest, params, ctx, limits);
  if (!converted.ok()) return converted.status();
  out.bundle = std::move(*converted);
  // Build beside the final place, then swap in, so a crash never leaves half a bundle there.
  // The temporary name is the host's and the process's: replicas on several hosts (each its own
  // pid 1, in containers) may share the cache folder.
  const std::string tmp = out.dir + ".tmp." + ProcessTag();
  fs::remove_all(tmp, ec);
  if (auto s = SaveBundle(out.bundle, tmp); !s.ok()) return s;
  fs::rename(tmp, out.dir, ec);
  if (ec) {
    // Another converter (the server runs several) may have put the same bundle there
    // meanwhile: keep a usable one, replace an unusable one.
    if (fs::exists(fs::path(out.dir) / kManifest, ec) && LoadBundle(out.dir, digest.key).ok()) {
      fs::remove_all(tmp, ec);
      return out;
    }
    fs::remove_all(out.dir, ec);
    ec.clear();
    fs::rename(tmp, out.dir, ec);
  }
  if (ec) return absl::UnavailableError("cannot move bundle into " + out.dir + ": " + ec.message());
  return out;
}

}  // namespace covplan
