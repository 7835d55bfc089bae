#include "core/model/mesh_loader.h"

#include <gtest/gtest.h>

#include "core/model/mesh_transform.h"
#include "core/model/mesh_validate.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using testing_util::DataPath;

struct Sample {
  const char* name;
  const char* path;  // under ../shared/models, or data/ for the generated sample
  size_t min_triangles;
  double extent_x, extent_y, extent_z;  // after the automatic up-axis fix
};

void PrintTo(const Sample& s, std::ostream* os) { *os << s.name; }

class LoadSample : public ::testing::TestWithParam<Sample> {};

// Every sample loads, converts to Z up and has the size its PROVENANCE states.
TEST_P(LoadSample, LoadsWithExpectedExtent) {
  const Sample& s = GetParam();
  std::string path = DataPath(s.path);
  if (std::string(s.name) != "artificial") {
    COVPLAN_SHARED_MODEL_OR_SKIP(shared, s.path);
    path = shared;
  }
  auto mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ApplyTransform(MeshTransform().Matrix(s.path), *mesh);
  ASSERT_TRUE(ValidateAndClean(ValidateOptions(), *mesh, nullptr).ok());
  EXPECT_GE(mesh->triangle_count(), s.min_triangles);
  Eigen::Vector3f lo, hi;
  mesh->Bounds(lo, hi);
  EXPECT_NEAR(hi.x() - lo.x(), s.extent_x, 0.1);
  EXPECT_NEAR(hi.y() - lo.y(), s.extent_y, 0.1);
  EXPECT_NEAR(hi.z() - lo.z(), s.extent_z, 0.1);
}

INSTANTIATE_TEST_SUITE_P(
    Samples, LoadSample,
    ::testing::Values(
        Sample{"artificial", "artificial_building.obj", 200, 16.0, 11.5, 3.0},
        // Every IFC element, IfcSpace volumes included (ApplyBimSemantics leaves them out).
        Sample{"duplex_ifc", "duplex_apartment/Duplex_A_20110907.ifc", 28000, 9.28, 26.57, 10.55},
        Sample{"duplex_ply", "duplex_apartment/duplex_apartment.ply", 27000, 9.28, 26.57, 8.18},
        Sample{"duplex_nodoors", "duplex_apartment/duplex_apartment_nodoors.ply", 26000, 9.28,
               26.57, 8.18},
        Sample{"small_house_visual", "aws_small_house/aws_small_house_visual.ply", 140000, 19.0,
               11.4, 3.0},
        Sample{"small_house_collision", "aws_small_house/aws_small_house_collision.ply", 4000, 19.0,
               11.4, 3.0},
        Sample{"willow_visual", "willowgarage_office/willowgarage_visual.ply", 13000, 58.6, 48.6,
               2.84}),
    [](const ::testing::TestParamInfo<Sample>& info) { return std::string(info.param.name); });

TEST(MeshLoader, KeepsElementNamesPerTriangle) {
  auto mesh = LoadMesh(DataPath("artificial_building.obj"));
  ASSERT_TRUE(mesh.ok());
  ASSERT_EQ(mesh->triangle_element.size(), mesh->triangle_count());
  bool ramp = false, slab = false;
  for (const auto& n : mesh->element_names) {
    ramp |= n == "ramp";
    slab |= n == "floor_slab";
  }
  EXPECT_TRUE(ramp);
  EXPECT_TRUE(slab);
}

TEST(MeshLoader, MissingFile) {
  auto mesh = LoadMesh("/nonexistent/building.obj");
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(mesh.status().message().find("/nonexistent/building.obj"), std::string::npos);
}

TEST(MeshLoader, EmptyFile) {
  const std::string path = testing_util::FreshDir("empty") + "/empty.obj";
  testing_util::WriteText(path, "");
  auto mesh = LoadMesh(path);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(mesh.status().message().find("empty"), std::string::npos);
}

// (A PLY whose header stops after "element vertex N" makes assimp 5.2.5 loop forever; that is
// why conversions run in a child process with a time limit, see docs/model-formats.md.)
TEST(MeshLoader, UnreadableFiles) {
  const std::string dir = testing_util::FreshDir("garbage");
  struct File {
    const char* name;
    const char* text;
    const char* says;  // besides "cannot read model"
  };
  const File files[] = {
      {"bad_magic.ply", "this is not a ply file at all\n1 2 3\n", ""},
      {"truncated.stl", "solid x\nfacet normal 0 0 1\n outer loop\n vertex 0 0", ""},
      {"garbage.fbx", "garbage", ""},
      // Formats outside the fuzzed ones are refused before assimp picks a reader for them.
      {"model.3ds", "MM\x10", "unsupported format '.3ds'"},
      {"collada.xml", "<COLLADA version=\"1.4.1\"></COLLADA>", "unsupported format '.xml'"},
      {"no_extension", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
       "unsupported format (no file extension)"},
  };
  for (const auto& [name, text, says] : files) {
    testing_util::WriteText(dir + "/" + name, text);
    auto mesh = LoadMesh(dir + "/" + name);
    EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument) << name;
    EXPECT_NE(mesh.status().message().find("cannot read model"), std::string::npos)
        << mesh.status();
    EXPECT_NE(mesh.status().message().find(says), std::string::npos) << mesh.status();
  }
}

// The one check before assimp reads a PLY (ply_header_check.h): a header that never ends (assimp
// reads it for ever) is refused; "end_header" with trailing blanks, as assimp takes it, is not.
TEST(MeshLoader, APlyHeaderMustEnd) {
  const std::string dir = testing_util::FreshDir("ply_header");
  const std::string body =
      "element vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int "
      "vertex_indices\n";
  testing_util::WriteText(dir + "/cut.ply", "ply\nformat ascii 1.0\n" + body);
  auto cut = LoadMesh(dir + "/cut.ply");
  EXPECT_NE(cut.status().message().find("the PLY header does not end"), std::string::npos)
      << cut.status();
  testing_util::WriteText(dir + "/tab.ply", "ply\nformat ascii 1.0\n" + body +
                                                "end_header\v\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_NE(LoadMesh(dir + "/tab.ply").status().message().find("control character"),
            std::string::npos);
  testing_util::WriteText(dir + "/blanks.ply", "ply\nformat ascii 1.0\n" + body +
                                                   "end_header \t\r\n0 0 0\n1 0 0\n0 1 0\n"
                                                   "3 0 1 2\n");
  auto blanks = LoadMesh(dir + "/blanks.ply");
  ASSERT_TRUE(blanks.ok()) << blanks.status();
  EXPECT_EQ(blanks->triangles.size(), 1u);
}

TEST(MeshLoader, PointsOnlyHasNoTriangles) {
  const std::string path = testing_util::FreshDir("points") + "/points.obj";
  testing_util::WriteText(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\np 1 2 3\n");
  auto mesh = LoadMesh(path);
  EXPECT_EQ(mesh.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(MeshLoader, FormatUpAxis) {
  EXPECT_FALSE(FormatIsYUp("a/b.IFC"));  // the web-ifc reader returns IFC Z up
  EXPECT_TRUE(FormatIsYUp("b.glb"));
  EXPECT_FALSE(FormatIsYUp("b.ply"));
  EXPECT_FALSE(FormatIsYUp("b.obj"));
}

}  // namespace
}  // namespace covplan
