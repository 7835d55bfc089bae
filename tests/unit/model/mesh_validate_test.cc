#include "core/model/mesh_validate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using testing_util::MakeBox;

TEST(MeshValidate, EmptyMeshIsAnError) {
  TriangleMesh mesh;
  const auto s = ValidateAndClean(ValidateOptions(), mesh, nullptr);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("no triangles"), std::string::npos);
}

TEST(MeshValidate, NonFiniteVertexIsAnError) {
  for (float bad :
       {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    TriangleMesh mesh = MakeBox({0, 0, 0}, {1, 1, 1});
    mesh.vertices[3].y() = bad;
    const auto s = ValidateAndClean(ValidateOptions(), mesh, nullptr);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("vertex 3"), std::string::npos) << s;
  }
}

TEST(MeshValidate, AbsurdExtentSuggestsScale) {
  TriangleMesh mesh = MakeBox({0, 0, 0}, {16000, 11500, 2800});  // a building in millimetres
  const auto s = ValidateAndClean(ValidateOptions(), mesh, nullptr);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("--scale 0.001"), std::string::npos) << s;
}

TEST(MeshValidate, TinyExtentWarns) {
  TriangleMesh mesh = MakeBox({0, 0, 0}, {0.016f, 0.0115f, 0.0028f});
  ValidateReport report;
  ASSERT_TRUE(ValidateAndClean(ValidateOptions(), mesh, &report).ok());
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("--scale 1000"), std::string::npos);
}

TEST(MeshValidate, OnlyDegenerateTrianglesIsAnError) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};  // collinear
  mesh.triangles = {{0, 1, 2}};
  mesh.triangle_element = {0};
  mesh.element_names = {"line"};
  EXPECT_EQ(ValidateAndClean(ValidateOptions(), mesh, nullptr).code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(MeshValidate, WeldsDuplicatesAndDropsDegenerates) {
  // Two boxes' worth of triangles with separate (duplicated) vertices, plus a degenerate one.
  TriangleMesh mesh;
  const TriangleMesh box = MakeBox({0, 0, 0}, {1, 1, 1});
  for (const auto& t : box.triangles) {
    const auto base = static_cast<uint32_t>(mesh.vertices.size());
    for (uint32_t i : t) mesh.vertices.push_back(box.vertices[i]);
    mesh.triangles.push_back({base, base + 1, base + 2});
    mesh.triangle_element.push_back(0);
  }
  mesh.triangles.push_back({0, 0, 1});
  mesh.triangle_element.push_back(0);
  mesh.element_names = {"box"};
  ValidateReport report;
  ASSERT_TRUE(ValidateAndClean(ValidateOptions(), mesh, &report).ok());
  EXPECT_EQ(mesh.vertices.size(), 8u);
  EXPECT_EQ(mesh.triangles.size(), 12u);
  EXPECT_EQ(report.removed_degenerate, 1u);
  EXPECT_EQ(report.merged_vertices, 36u - 8u);
  EXPECT_NEAR(mesh.total_area(), 6.0, 1e-5);
}

TEST(MeshValidate, AcceptsOpenAndDoubleSidedMeshes) {
  // A single quad, and the same quad with the reverse winding: open and double-sided.
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 2, 1}, {0, 3, 2}};
  mesh.triangle_element = {0, 0, 0, 0};
  mesh.element_names = {"sheet"};
  ASSERT_TRUE(ValidateAndClean(ValidateOptions(), mesh, nullptr).ok());
  EXPECT_EQ(mesh.triangles.size(), 4u);
}

}  // namespace
}  // namespace covplan
