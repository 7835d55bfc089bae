// Cutting a convex polygon out of a triangle (internal/convex_cut.h): the pieces tile the
// remainder, whichever way the two overlap.
#include "core/model/internal/convex_cut.h"

#include <gtest/gtest.h>

namespace covplan::internal {
namespace {

double Area(const std::vector<Polygon2d>& pieces) {
  double a = 0.0;
  for (const auto& p : pieces) {
    EXPECT_GT(SignedArea(p), 0.0);  // counter-clockwise
    a += SignedArea(p);
  }
  return a;
}

bool Inside(const Polygon2d& convex, const Eigen::Vector2d& q) {
  for (size_t i = 0; i < convex.size(); ++i) {
    const Eigen::Vector2d d = convex[(i + 1) % convex.size()] - convex[i], r = q - convex[i];
    if (d.x() * r.y() - d.y() * r.x() < -1e-12) return false;
  }
  return true;
}

const std::array<Eigen::Vector2d, 3> kTri = {Eigen::Vector2d(0, 0), Eigen::Vector2d(10, 0),
                                             Eigen::Vector2d(0, 10)};  // area 50

TEST(ConvexCut, HullIsCounterClockwiseWithoutInnerPoints) {
  const Polygon2d h = ConvexHull({{0, 0}, {2, 0}, {1, 1}, {2, 2}, {0, 2}, {1, 0.5}, {2, 0}});
  ASSERT_EQ(h.size(), 4u);
  EXPECT_DOUBLE_EQ(SignedArea(h), 4.0);
  EXPECT_LT(ConvexHull({{0, 0}, {1, 1}}).size(), 3u);
}

TEST(ConvexCut, SquareInsideTheTriangleLeavesARing) {
  const Polygon2d square = {{1, 1}, {3, 1}, {3, 3}, {1, 3}};
  const auto pieces = SubtractConvex(kTri, square);
  EXPECT_NEAR(Area(pieces), 50.0 - 4.0, 1e-9);
  // Each piece lies outside one of the square's edges, so none reaches into it.
  const Polygon2d inner = {{1.001, 1.001}, {2.999, 1.001}, {2.999, 2.999}, {1.001, 2.999}};
  for (const auto& p : pieces) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& v : p) c += v;
    EXPECT_FALSE(Inside(inner, c / static_cast<double>(p.size())));
  }
}

TEST(ConvexCut, OverlapDisjointAndCovering) {
  // Half of the square [-1,1]^2 lies in the triangle's corner: 1 m² of it.
  const Polygon2d corner = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  EXPECT_NEAR(Area(SubtractConvex(kTri, corner)), 49.0, 1e-9);
  const Polygon2d far = {{20, 20}, {21, 20}, {21, 21}};
  const auto whole = SubtractConvex(kTri, far);
  ASSERT_EQ(whole.size(), 1u);
  EXPECT_NEAR(Area(whole), 50.0, 1e-9);
  const Polygon2d big = {{-1, -1}, {20, -1}, {20, 20}, {-1, 20}};
  EXPECT_TRUE(SubtractConvex(kTri, big).empty());
  // A degenerate cut takes nothing.
  EXPECT_NEAR(Area(SubtractConvex(kTri, {{1, 1}, {2, 2}})), 50.0, 1e-9);
}

}  // namespace
}  // namespace covplan::internal
