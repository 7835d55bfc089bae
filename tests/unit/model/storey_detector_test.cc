#include "core/model/storey_detector.h"

#include <gtest/gtest.h>

#include "core/model/building_generator.h"

namespace covplan {
namespace {

TEST(StoreyDetector, ArtificialBuildingHasOneStoreyDespiteTheRaisedPart) {
  const auto levels = DetectStoreys(GenerateArtificialBuilding(), StoreyOptions());
  ASSERT_EQ(levels.size(), 1u);
  EXPECT_NEAR(levels[0].height_m, 0.0, 0.05);
  EXPECT_GT(levels[0].floor_area_m2, 150.0);
}

TEST(StoreyDetector, FindsEveryStoreyAndTheRoof) {
  StoreyBuildingOptions o;
  o.storeys = 4;
  const auto levels = DetectStoreys(GenerateStoreyBuilding(o), StoreyOptions());
  ASSERT_EQ(levels.size(), 5u);  // 4 floors + roof
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(levels[k].height_m, k * o.storey_height_m, 0.05);
  EXPECT_EQ(StoreyOf(levels, 0.5), 0);
  EXPECT_EQ(StoreyOf(levels, 2.9), 1);  // within the tolerance below storey 1
  EXPECT_EQ(StoreyOf(levels, 7.0), 2);
  EXPECT_EQ(StoreyOf(levels, -3.0), 0);
}

}  // namespace
}  // namespace covplan
