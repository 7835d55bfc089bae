#include "core/model/building_generator.h"

#include <gtest/gtest.h>

#include "core/util/file_io.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

TEST(BuildingGenerator, ArtificialBuildingMatchesThePaper) {
  const TriangleMesh m = GenerateArtificialBuilding();
  Eigen::Vector3f lo, hi;
  m.Bounds(lo, hi);
  const double footprint = (hi.x() - lo.x()) * (hi.y() - lo.y());
  EXPECT_NEAR(footprint, 183.0, 2.0);  // paper §IV: ~183 m²
  EXPECT_NEAR(hi.z(), 2.8, 1e-6);      // wall height
}

TEST(BuildingGenerator, BundledSampleIsTheGeneratorsOutput) {
  // data/artificial_building.obj must be exactly what `covplan generate artificial` writes.
  const std::string path = testing_util::FreshDir("gen") + "/a.obj";
  ASSERT_TRUE(WriteObj(GenerateArtificialBuilding(), path).ok());
  auto fresh = ReadFile(path);
  auto bundled = ReadFile(testing_util::DataPath("artificial_building.obj"));
  ASSERT_TRUE(fresh.ok() && bundled.ok());
  EXPECT_EQ(*fresh, *bundled) << "regenerate with: covplan generate artificial --out "
                                 "data/artificial_building.obj";
}

TEST(BuildingGenerator, StoreysAreDeterministicAndScale) {
  StoreyBuildingOptions o;
  o.storeys = 3;
  const TriangleMesh a = GenerateStoreyBuilding(o), b = GenerateStoreyBuilding(o);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.triangles, b.triangles);
  Eigen::Vector3f lo, hi;
  a.Bounds(lo, hi);
  EXPECT_NEAR(hi.z(), 3 * o.storey_height_m, 1e-5);  // roof top
  EXPECT_LE(StairRiserM(o), o.max_riser_m);
  // 10 storeys of 50 x 30 m: the 15,000 m² benchmark building.
  StoreyBuildingOptions big;
  big.storeys = 10;
  big.width_m = 50;
  big.depth_m = 30;
  const TriangleMesh large = GenerateStoreyBuilding(big);
  EXPECT_GT(large.triangles.size(), 10 * a.triangles.size() / 3);
}

}  // namespace
}  // namespace covplan
