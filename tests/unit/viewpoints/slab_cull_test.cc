// SlabCull: cells of another storey behind a closed slab are hidden; an opening, a box that
// reaches into the slab's band, or a single storey hide nothing.
#include "core/viewpoints/slab_cull.h"

#include <gtest/gtest.h>

#include <memory>

#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

using Eigen::Vector3f;
using testing_util::MakeBox;

struct TwoStoreys {
  std::unique_ptr<RayScene> rays;
  std::vector<StoreyLevel> storeys;
};

// A 10 × 10 m ground slab and an upper slab from 3.0 to 3.2 m, with a 2 × 2 m opening at
// x, y in [6, 8] when `opening` (the slab is then four boxes around it).
TwoStoreys Build(bool opening) {
  TriangleMesh m = MakeBox({0, 0, -0.2f}, {10, 10, 0});
  if (opening) {
    m.Append(MakeBox({0, 0, 3}, {6, 10, 3.2f}));
    m.Append(MakeBox({8, 0, 3}, {10, 10, 3.2f}));
    m.Append(MakeBox({6, 0, 3}, {8, 6, 3.2f}));
    m.Append(MakeBox({6, 8, 3}, {8, 10, 3.2f}));
  } else {
    m.Append(MakeBox({0, 0, 3}, {10, 10, 3.2f}));
  }
  TwoStoreys b;
  auto rays = RayScene::Build(m);
  EXPECT_TRUE(rays.ok()) << rays.status();
  b.rays = std::move(*rays);
  b.storeys.resize(2);
  b.storeys[0].height_m = 0;
  b.storeys[1].height_m = 3.2;
  return b;
}

// The footprint [0, 9.9] m: 20 × 20 columns of 0.5 m.
SlabCull Cull(const TwoStoreys& b) { return SlabCull(*b.rays, b.storeys, {0, 0}, {9.9, 9.9}); }

TEST(SlabCull, AClosedSlabHidesTheOtherStoreyBothWays) {
  const TwoStoreys b = Build(false);
  const SlabCull slabs = Cull(b);
  ASSERT_EQ(slabs.boundary_count(), 1u);
  EXPECT_DOUBLE_EQ(slabs.ClosedShare(0), 1.0);
  EXPECT_TRUE(slabs.Hides({5, 5, 1.2f}, {4, 4, 4}, {5, 5, 5}));
  EXPECT_TRUE(slabs.Hides({5, 5, 4.5f}, {2, 2, 0.2f}, {3, 3, 1.2f}));
  // A box on the same storey, or one reaching into the slab's band, is not the cull's business.
  EXPECT_FALSE(slabs.Hides({5, 5, 1.2f}, {2, 2, 0.5f}, {3, 3, 2}));
  EXPECT_FALSE(slabs.Hides({5, 5, 1.2f}, {2, 2, 3.1f}, {3, 3, 4}));
  // Seen past the slab's edge, over the footprint's border: nothing is known there.
  EXPECT_FALSE(slabs.Hides({5, 5, 1.2f}, {11, 4, 4}, {12, 5, 5}));
}

TEST(SlabCull, AnOpeningHidesNothingSeenThroughIt) {
  const TwoStoreys b = Build(true);
  const SlabCull slabs = Cull(b);
  ASSERT_EQ(slabs.boundary_count(), 1u);
  EXPECT_NEAR(slabs.ClosedShare(0), 1.0 - 4.0 / 100.0, 0.01);
  EXPECT_FALSE(slabs.Hides({7, 7, 1.2f}, {6.5f, 6.5f, 4}, {7.5f, 7.5f, 5})) << "right through it";
  EXPECT_FALSE(slabs.Hides({5, 7, 1.2f}, {8, 7, 4}, {9, 8, 5})) << "slanted through it";
  EXPECT_TRUE(slabs.Hides({2, 2, 1.2f}, {2, 3, 4}, {3, 4, 5})) << "far from it";
}

TEST(SlabCull, OneStoreyHasNoBoundary) {
  TwoStoreys b = Build(false);
  b.storeys.resize(1);
  const SlabCull slabs = Cull(b);
  EXPECT_EQ(slabs.boundary_count(), 0u);
  EXPECT_FALSE(slabs.Hides({5, 5, 1.2f}, {4, 4, 4}, {5, 5, 5}));
}

}  // namespace
}  // namespace covplan
