// The model-frame checks (frame_check.h): far from the origin, a wrong unit, a wrong up axis.
#include "core/model/frame_check.h"

#include <gtest/gtest.h>

#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using testing_util::MakeBox;

TEST(FrameCheck, NearTheOriginNothingMoves) {
  TriangleMesh m = MakeBox({0, 0, 0}, {10, 8, 3});
  auto offset = RecentreFarModel(m);
  ASSERT_TRUE(offset.ok());
  EXPECT_TRUE(offset->isZero());
  EXPECT_EQ(m.vertices.front(), MakeBox({0, 0, 0}, {10, 8, 3}).vertices.front());
}

TEST(FrameCheck, FarModelIsRecentredWholeMetresPerFarAxis) {
  TriangleMesh m = MakeBox({20000, 30000, 100}, {20010, 30008, 103});
  auto offset = RecentreFarModel(m);
  ASSERT_TRUE(offset.ok()) << offset.status();
  EXPECT_EQ(*offset, Eigen::Vector3d(20005, 30004, 0));  // z is near: it stays
  Eigen::Vector3f lo, hi;
  m.Bounds(lo, hi);
  EXPECT_NEAR(lo.x(), -5, 1e-3);
  EXPECT_NEAR(hi.y(), 4, 1e-3);
  EXPECT_NEAR(lo.z(), 100, 1e-3);
}

TEST(FrameCheck, MapCoordinatesTooCoarseForFloat32AreRefusedWithTheFix) {
  TriangleMesh m = MakeBox({500000, 5400000, 112}, {500016, 5400011, 115});
  auto offset = RecentreFarModel(m);
  ASSERT_EQ(offset.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(offset.status().message().find("0.5 m apart"), std::string::npos) << offset.status();
  EXPECT_NE(offset.status().message().find("local coordinates"), std::string::npos);
}

TEST(FrameCheck, CentimetresAreRefusedNamingTheScale) {
  const TriangleMesh m = MakeBox({0, 0, 0}, {1600, 1150, 300});
  std::vector<StoreyLevel> one(1);
  const absl::Status s = CheckLikelyUnit(m, one);
  ASSERT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("--scale 0.01"), std::string::npos) << s;
  // A real tower: 150 m with 40 floor levels.
  std::vector<StoreyLevel> forty(40);
  EXPECT_TRUE(CheckLikelyUnit(MakeBox({0, 0, 0}, {40, 30, 150}), forty).ok());
  EXPECT_TRUE(CheckLikelyUnit(MakeBox({0, 0, 0}, {16, 11, 3}), one).ok());
}

// The sample scaled to 16 mm (issue 25): said as a unit problem, not "zero target area".
TEST(FrameCheck, ABuildingOfMillimetresIsRefusedNamingTheScale) {
  std::vector<StoreyLevel> one(1);
  const absl::Status s = CheckLikelyUnit(MakeBox({0, 0, 0}, {0.016f, 0.0115f, 0.003f}), one);
  ASSERT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("far too small"), std::string::npos) << s;
  EXPECT_NE(s.message().find("--scale"), std::string::npos) << s;
}

TEST(FrameCheck, YUpReadAsZUpIsWarnedNamingTheOption) {
  const auto w = LikelyWrongUpAxis(MakeBox({0, 0, 0}, {16, 3, 11.5}));
  ASSERT_TRUE(w.has_value());
  EXPECT_NE(w->find("--up-axis y"), std::string::npos) << *w;
  EXPECT_FALSE(LikelyWrongUpAxis(MakeBox({0, 0, 0}, {16, 11.5, 3})).has_value());
  EXPECT_FALSE(LikelyWrongUpAxis(MakeBox({0, 0, 0}, {20, 30, 60})).has_value());  // a tower
}

}  // namespace
}  // namespace covplan
