#include "core/model/internal/ply_precheck.h"

#include <gtest/gtest.h>

#include "core/model/mesh_loader.h"
#include "tests/unit/model/test_meshes.h"

namespace covplan {
namespace {

const char kHeader[] =
    "ply\nformat binary_little_endian 1.0\ncomment one triangle\nelement vertex 3\n"
    "property float x\nproperty float y\nproperty float z\nelement face 1\n"
    "property list uchar int vertex_indices\nend_header\n";

std::string Body() {
  std::string b;
  const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  b.append(reinterpret_cast<const char*>(v), sizeof(v));
  b.push_back(3);
  const int f[3] = {0, 1, 2};
  b.append(reinterpret_cast<const char*>(f), sizeof(f));
  return b;
}

std::string Write(const std::string& name, const std::string& bytes) {
  return testing_util::WriteInFreshDir("ply_precheck", name, bytes);
}

TEST(PlyPrecheck, ACompleteBinaryFilePassesAndLoads) {
  const std::string path = Write("ok.ply", kHeader + Body());
  EXPECT_TRUE(internal::PrecheckPly(path).ok());
  auto mesh = LoadMesh(path);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->triangles.size(), 1u);
}

// Cut-off binary data: assimp 5.2 segfaults on such files, so the loader refuses them first.
TEST(PlyPrecheck, ATruncatedBinaryBodyIsRefused) {
  const std::string path = Write("cut.ply", kHeader + Body().substr(0, 20));
  const auto s = internal::PrecheckPly(path);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("cut off"), std::string::npos) << s;
  EXPECT_EQ(LoadMesh(path).status().code(), absl::StatusCode::kInvalidArgument);
}

// A header cut before end_header: assimp 5.2 loops forever on it.
TEST(PlyPrecheck, AHeaderWithoutEndIsRefused) {
  const std::string path = Write("head.ply", "ply\nformat ascii 1.0\nelement vertex 8\n");
  const auto s = LoadMesh(path).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("end_header"), std::string::npos) << s;
}

TEST(PlyPrecheck, UnknownTypesAndFormatsAreRefused) {
  EXPECT_FALSE(internal::PrecheckPly(Write("t.ply",
                                           "ply\nformat ascii 1.0\nelement vertex 1\n"
                                           "property quaternion q\nend_header\n"))
                   .ok());
  EXPECT_FALSE(internal::PrecheckPly(Write("f.ply", "ply\nformat utf16 1.0\nend_header\n")).ok());
  EXPECT_FALSE(internal::PrecheckPly(Write("m.ply", "not a ply\n")).ok());
}

}  // namespace
}  // namespace covplan
