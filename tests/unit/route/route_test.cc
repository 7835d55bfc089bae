#include <gtest/gtest.h>

#include "core/model/building_generator.h"
#include "core/model/model_bundle.h"
#include "core/model/profile_loader.h"
#include "core/route/path_costs.h"
#include "core/route/route_builder.h"
#include "tests/support/test_meshes.h"

namespace covplan {
namespace {

class RouteOnArtificial : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { bundle_ = &testing_util::ArtificialBundle(); }
  static NavPoint Snap(float x, float y, float z) {
    return *bundle_->navmesh->Snap({x, y, z}, 0.5);
  }
  static const ModelBundle* bundle_;
};
const ModelBundle* RouteOnArtificial::bundle_ = nullptr;

TEST_F(RouteOnArtificial, CostsAreGeodesicLengths) {
  const std::vector<NavPoint> pts = {Snap(1.5f, 1.5f, 0), Snap(8, 4, 0), Snap(14, 3, 0.5f),
                                     Snap(1.5f, 9, 0), Snap(9, 9, 0)};
  Context ctx;
  const PathCosts pc = ComputePathCosts(*bundle_->navmesh, pts, ctx);
  EXPECT_TRUE(pc.unreachable.empty());
  for (size_t i = 0; i < pts.size(); ++i) {
    EXPECT_EQ(pc.costs(i, i), 0.0);
    for (size_t j = 0; j < pts.size(); ++j) {
      EXPECT_EQ(pc.costs(i, j), pc.costs(j, i));
      const double straight = (pts[i].position - pts[j].position).norm();
      EXPECT_GE(pc.costs(i, j), straight - 1e-3) << i << " " << j;
      if (i == j) continue;
      // Close to the length of Detour's funnel path (both are approximations of the geodesic
      // from above; the graph one bends at polygon corners and portal points).
      auto path = bundle_->navmesh->StraightPath(pts[i], pts[j]);
      ASSERT_TRUE(path.ok()) << path.status();
      double len = 0;
      for (size_t k = 1; k < path->size(); ++k) len += ((*path)[k] - (*path)[k - 1]).norm();
      EXPECT_NEAR(pc.costs(i, j), len, 0.1 * len + 0.2) << i << " " << j;
    }
  }
  // Up the ramp: the platform point (14, 3) is far more than its straight-line distance from
  // the hall point, since the 0.5 m edge cannot be climbed.
  EXPECT_GT(pc.costs(1, 2), (pts[1].position - pts[2].position).norm() + 1.0);
}

TEST_F(RouteOnArtificial, UnreachablePairsAreInfiniteAndReported) {
  const std::vector<NavPoint> pts = {Snap(1.5f, 1.5f, 0), Snap(14, 10, 0)};  // the doorless room
  Context ctx;
  const PathCosts pc = ComputePathCosts(*bundle_->navmesh, pts, ctx);
  EXPECT_TRUE(std::isinf(pc.costs(0, 1)));
  ASSERT_EQ(pc.unreachable.size(), 1u);
  EXPECT_FALSE(BuildRoute(*bundle_->navmesh, pts).ok()) << "never a straight line through walls";
}

TEST_F(RouteOnArtificial, EverySegmentLiesOnTheNavmesh) {
  const std::vector<NavPoint> stops = {Snap(1.5f, 1.5f, 0), Snap(14, 3, 0.5f), Snap(1.5f, 9, 0),
                                       Snap(9, 9, 0)};
  auto route = BuildRoute(*bundle_->navmesh, stops);
  ASSERT_TRUE(route.ok()) << route.status();
  ASSERT_EQ(route->waypoint_index.size(), stops.size());
  double length = 0;
  for (size_t k = 0; k < stops.size(); ++k) {
    EXPECT_LT((route->points[route->waypoint_index[k]] - stops[k].position).norm(), 0.05);
    if (k > 0) {
      EXPECT_GT(route->waypoint_index[k], route->waypoint_index[k - 1]);
    }
  }
  for (size_t i = 0; i + 1 < route->points.size(); ++i) {
    const Eigen::Vector3f a = route->points[i], b = route->points[i + 1];
    length += (b - a).norm();
    const int samples = 1 + static_cast<int>((b - a).norm() / 0.1f);
    for (int s = 0; s <= samples; ++s) {
      const Eigen::Vector3f p = a + (b - a) * (static_cast<float>(s) / samples);
      auto on = bundle_->navmesh->Snap(p, 0.3);
      ASSERT_TRUE(on.ok()) << p.transpose();
      const Eigen::Vector3f d = on->position - p;
      EXPECT_LT(std::hypot(d.x(), d.y()), 0.05f)
          << "segment leaves the navmesh at " << p.transpose();
    }
  }
  EXPECT_NEAR(route->length_m, length, 1e-3);
}

}  // namespace
}  // namespace covplan
