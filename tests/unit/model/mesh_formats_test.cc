// Every format the loader promises, made from the artificial building with assimp's exporter
// and read back: same triangles, same area, element names where the format has them.
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include "core/model/mesh_loader.h"
#include "core/model/mesh_validate.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

TEST(MeshFormats, ExportedCopiesLoadAlike) {
  const std::string source = testing_util::DataPath("artificial_building.obj");
  auto reference = LoadMesh(source);
  ASSERT_TRUE(reference.ok());
  ASSERT_TRUE(ValidateAndClean(ValidateOptions(), *reference, nullptr).ok());
  const double area = reference->total_area();

  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(source, aiProcess_Triangulate);
  ASSERT_NE(scene, nullptr);
  const std::string dir = testing_util::FreshDir("formats");
  // FBX is written as ASCII: assimp 5.2.5 cannot read back its own binary FBX export
  // ("block offset is out of range"); real FBX files from other tools read fine.
  const std::pair<const char*, const char*> formats[] = {
      {"stl", "stl"},  {"stlb", "stl"},    {"plyb", "ply"}, {"gltf2", "gltf"},
      {"glb2", "glb"}, {"collada", "dae"}, {"fbxa", "fbx"}};
  Assimp::Exporter exporter;
  for (const auto& [id, ext] : formats) {
    const std::string path = dir + "/building_" + id + "." + ext;
    ASSERT_EQ(exporter.Export(scene, id, path), aiReturn_SUCCESS)
        << id << ": " << exporter.GetErrorString();
    auto mesh = LoadMesh(path);
    ASSERT_TRUE(mesh.ok()) << id << ": " << mesh.status();
    ASSERT_TRUE(ValidateAndClean(ValidateOptions(), *mesh, nullptr).ok()) << id;
    EXPECT_EQ(mesh->triangle_count(), reference->triangle_count()) << id;
    EXPECT_NEAR(mesh->total_area(), area, 1e-3 * area) << id;
    if (std::string(ext) == "dae" || std::string(ext) == "gltf" || std::string(ext) == "fbx") {
      EXPECT_GT(mesh->element_names.size(), 10u) << id << " keeps node names";
    }
  }
}

}  // namespace
}  // namespace covplan
