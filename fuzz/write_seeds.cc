// Writes the seed corpora of the fuzz targets: the sample building exported by assimp to each
// format the importer reads, the duplex apartment's IFC, and the files of a small bundle (one
// per decoder, with the decoder's selector byte first).
//   covplan_fuzz_write_seeds OUT_DIR
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/model/building_generator.h"
#include "core/model/internal/bundle_codec.h"
#include "core/model/model_bundle.h"
#include "core/model/profile_loader.h"
#include "core/util/context.h"

namespace fs = std::filesystem;

namespace {

void Write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path data = covplan::DataDir();
  const std::string source = (data / "artificial_building.obj").string();
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(source, aiProcess_Triangulate);
  if (scene == nullptr) return 1;
  std::error_code ec;
  fs::create_directories(out / "obj", ec);
  fs::copy_file(source, out / "obj" / "artificial_building.obj",
                fs::copy_options::overwrite_existing, ec);
  const std::pair<const char*, const char*> formats[] = {
      {"ply", "ply"},    {"plyb", "ply"}, {"stl", "stl"},     {"stlb", "stl"},
      {"gltf2", "gltf"}, {"glb2", "glb"}, {"collada", "dae"}, {"fbxa", "fbx"}};
  Assimp::Exporter exporter;
  for (const auto& [id, ext] : formats) {
    fs::create_directories(out / ext, ec);
    const fs::path path = out / ext / (std::string("building_") + id + "." + ext);
    if (exporter.Export(scene, id, path.string()) != aiReturn_SUCCESS) {
      std::fprintf(stderr, "export %s: %s\n", id, exporter.GetErrorString());
      return 1;
    }
  }

  // A small bundle: one storey, 6 m x 6 m, coarse targets, so the seeds stay small.
  covplan::StoreyBuildingOptions small;
  small.storeys = 1;
  small.width_m = 6;
  small.depth_m = 6;
  small.room_width_m = 3;
  const std::string obj = (out / "small.obj").string();
  if (!covplan::WriteObj(covplan::GenerateStoreyBuilding(small), obj).ok()) return 1;
  covplan::v1::ConversionParams params;
  *params.mutable_robot() = *covplan::LoadRobotProfile("spot");
  params.set_target_leaf_m(0.5);
  params.set_octomap_resolution_m(0.2);
  params.set_sdf_voxel_m(0.2);
  covplan::Context ctx;
  auto bundle = covplan::ConvertModel(obj, params, ctx);
  if (!bundle.ok()) {
    std::fprintf(stderr, "%s\n", std::string(bundle.status().message()).c_str());
    return 1;
  }
  fs::remove(obj, ec);
  const std::string files[] = {covplan::internal::SerializeMesh(bundle->mesh),
                               covplan::internal::SerializeTargets(*bundle),
                               covplan::internal::SerializeOctree(*bundle->occupancy),
                               bundle->distance_field.Serialize(), bundle->navmesh->Serialize()};
  for (int i = 0; i < 5; ++i) {
    Write(out / "bundle" / ("file" + std::to_string(i)),
          std::string(1, static_cast<char>(i)) + files[i]);
  }
  std::printf("seeds in %s\n", out.c_str());
  return 0;
}
