#include "core/model/ray_scene.h"

#include <gtest/gtest.h>

#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

TEST(RayScene, OcclusionAndFirstHit) {
  // A wall at x in [1, 1.2].
  auto scene = RayScene::Build(testing_util::MakeBox({1, -5, -5}, {1.2f, 5, 5}));
  ASSERT_TRUE(scene.ok());
  const RayScene& rs = **scene;
  EXPECT_TRUE(rs.Occluded({0, 0, 0}, {3, 0, 0}));
  EXPECT_FALSE(rs.Occluded({0, 0, 0}, {0.9f, 0, 0}));
  // A target on the wall's near face is visible: the end epsilon skips its own surface.
  EXPECT_FALSE(rs.Occluded({0, 0, 0}, {1.0f, 0.5f, 0}));
  EXPECT_FALSE(rs.Occluded({0, 0, 0}, {0, 3, 0}));  // parallel to the wall
  unsigned tri = 99;
  EXPECT_NEAR(rs.FirstHit({0, 0, 0}, {1, 0, 0}, 10, &tri), 1.0f, 1e-5f);
  EXPECT_LT(tri, 12u);
  EXPECT_LT(rs.FirstHit({0, 0, 0}, {-1, 0, 0}, 10), 0.0f);
}

}  // namespace
}  // namespace covplan
