#include "core/model/distance_field.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "core/model/distance_field_builder.h"
#include "core/model/target_orientation.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using Eigen::Vector3f;

DistanceField Build(const TriangleMesh& m, const std::vector<Vector3f>& seeds = {}) {
  Context ctx;
  return BuildDistanceField(m, {0.05, 0.15}, seeds, ctx);
}

TEST(DistanceField, SolidBoxSignAndGradient) {
  const DistanceField f = Build(testing_util::MakeBox({0, 0, 0}, {1, 1, 1}));
  struct Probe {
    Vector3f p, outward;
  };
  const Probe faces[] = {{{1.0f, 0.5f, 0.5f}, {1, 0, 0}}, {{0.0f, 0.5f, 0.5f}, {-1, 0, 0}},
                         {{0.5f, 1.0f, 0.5f}, {0, 1, 0}}, {{0.5f, 0.0f, 0.5f}, {0, -1, 0}},
                         {{0.5f, 0.5f, 1.0f}, {0, 0, 1}}, {{0.5f, 0.5f, 0.0f}, {0, 0, -1}}};
  for (const auto& face : faces) {
    for (float depth : {-0.1f, -0.07f, 0.07f, 0.1f}) {  // negative = inside
      const Vector3f p = face.p + depth * face.outward;
      float d = 0;
      Vector3f g;
      ASSERT_TRUE(f.DistanceAndGradient(p, &d, &g)) << p.transpose();
      EXPECT_NEAR(d, depth, 0.03) << p.transpose();
      EXPECT_GT(g.normalized().dot(face.outward), 0.95f) << p.transpose() << " g " << g.transpose();
      EXPECT_NEAR(g.norm(), 1.0f, 0.25f);
    }
  }
  float d;
  EXPECT_FALSE(f.Distance({0.5f, 0.5f, 0.5f}, &d));  // the centre is outside the band
}

TEST(DistanceField, OpenSheetIsPositiveOnBothSides) {
  // A non-watertight surface: one square, free space above and below.
  TriangleMesh sheet;
  sheet.vertices = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  sheet.triangle_element = {0, 0};
  sheet.element_names = {"sheet"};
  const DistanceField f = Build(sheet);
  for (float z : {-0.1f, 0.1f}) {
    float d = 0;
    Vector3f g;
    ASSERT_TRUE(f.DistanceAndGradient({1, 1, z}, &d, &g));
    EXPECT_NEAR(d, std::abs(z), 0.03);
    EXPECT_GT(g.z() * z, 0) << "gradient points away from the sheet";
  }
}

TEST(DistanceField, ClosedRoomAirIsFreeWhenSeeded) {
  // A hollow closed room (inner and outer walls): without a seed its air counts as enclosed.
  TriangleMesh shell = testing_util::MakeBox({0, 0, 0}, {3, 3, 3}, "outer");
  TriangleMesh inner = testing_util::MakeBox({0.2f, 0.2f, 0.2f}, {2.8f, 2.8f, 2.8f}, "inner");
  for (auto& t : inner.triangles) std::swap(t[1], t[2]);  // faces point into the room
  shell.Append(inner);
  const Vector3f near_inner_wall(1.5f, 0.3f, 1.5f);  // 0.1 m into the air
  float d = 0;
  ASSERT_TRUE(Build(shell).Distance(near_inner_wall, &d));
  EXPECT_LT(d, 0);
  ASSERT_TRUE(Build(shell, {{1.5f, 1.5f, 1.5f}}).Distance(near_inner_wall, &d));
  EXPECT_NEAR(d, 0.1, 0.03);
  ASSERT_TRUE(Build(shell, {{1.5f, 1.5f, 1.5f}}).Distance({1.5f, 0.1f, 1.5f}, &d));
  EXPECT_LT(d, 0) << "inside the wall";
}

TEST(DistanceField, SerializeRoundTripAndCorruption) {
  const DistanceField f = Build(testing_util::MakeBox({0, 0, 0}, {1, 1, 1}));
  const std::string bytes = f.Serialize();
  auto g = DistanceField::Deserialize(bytes);
  ASSERT_TRUE(g.ok());
  EXPECT_TRUE(*g == f);
  EXPECT_EQ(DistanceField::Deserialize(bytes.substr(0, bytes.size() / 2)).status().code(),
            absl::StatusCode::kDataLoss);
  EXPECT_EQ(DistanceField::Deserialize("garbage").status().code(), absl::StatusCode::kDataLoss);
}

// SortBlocks orders the blocks in place: voxels set block by block in a shuffled order give the
// bytes of the same voxels set in order, and every value stays where it was set.
TEST(DistanceField, SortBlocksGivesTheSameBytesForAnyOrderOfBlocks) {
  const Eigen::Vector3i dims(64, 48, 40);
  std::vector<Eigen::Vector3i> voxels;
  for (int k = 0; k < dims.z(); k += 3) {
    for (int j = 0; j < dims.y(); j += 5) {
      for (int i = 0; i < dims.x(); i += 7) voxels.emplace_back(i, j, k);
    }
  }
  auto value = [](const Eigen::Vector3i& v) {
    return 0.001f * ((v.x() * 7 + v.y() * 3 + v.z()) % 140 - 70);
  };
  DistanceField in_order(Eigen::Vector3d::Zero(), 0.05, dims, 0.15);
  for (const auto& v : voxels) in_order.Set(v.x(), v.y(), v.z(), value(v));
  std::vector<Eigen::Vector3i> shuffled = voxels;
  std::mt19937 rng(11);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  DistanceField any_order(Eigen::Vector3d::Zero(), 0.05, dims, 0.15);
  for (const auto& v : shuffled) any_order.Set(v.x(), v.y(), v.z(), value(v));
  ASSERT_GT(any_order.block_count(), 100u);
  EXPECT_NE(any_order.Serialize(), in_order.Serialize()) << "allocation order shows before sorting";
  in_order.SortBlocks();
  any_order.SortBlocks();
  EXPECT_EQ(any_order.Serialize(), in_order.Serialize());
  for (const auto& v : voxels) {
    float d = 0;
    ASSERT_TRUE(any_order.Get(v.x(), v.y(), v.z(), &d));
    EXPECT_NEAR(d, value(v), 1e-5f);
  }
}

}  // namespace
}  // namespace covplan

namespace covplan {
namespace {

TEST(TargetOrientation, FlipsInwardNormalsAndMarksSheetsTwoSided) {
  const DistanceField box = Build(testing_util::MakeBox({0, 0, 0}, {1, 1, 1}));
  std::vector<TargetPoint> targets = {
      {{1.0f, 0.5f, 0.5f}, {1, 0, 0}, 0, 0, 0},   // outward already
      {{0.5f, 1.0f, 0.5f}, {0, -1, 0}, 0, 0, 0},  // wound inward
  };
  OrientationCounts c = OrientTargetNormals(box, 0.1, targets);
  EXPECT_EQ(c.flipped, 1u);
  EXPECT_EQ(targets[0].normal, Vector3f(1, 0, 0));
  EXPECT_EQ(targets[1].normal, Vector3f(0, 1, 0));

  TriangleMesh sheet;
  sheet.vertices = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  sheet.triangle_element = {0, 0};
  sheet.element_names = {"sheet"};
  std::vector<TargetPoint> on_sheet = {{{1, 1, 0}, {0, 0, 1}, 0, 0, 0}};
  c = OrientTargetNormals(Build(sheet), 0.1, on_sheet);
  EXPECT_EQ(c.two_sided, 1u);
  EXPECT_EQ(on_sheet[0].normal, Vector3f::Zero());
}

}  // namespace
}  // namespace covplan
