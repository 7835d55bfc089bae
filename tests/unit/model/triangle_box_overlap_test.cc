#include "core/model/internal/triangle_box_overlap.h"

#include <gtest/gtest.h>

#include <random>

namespace covplan::internal {
namespace {

using Eigen::Vector3d;

TEST(TriangleBoxOverlap, BasicCases) {
  const Vector3d h(0.5, 0.5, 0.5);
  // Triangle through the box.
  EXPECT_TRUE(TriangleBoxOverlap({0, 0, 0}, h, {-2, -2, 0}, {2, -2, 0}, {0, 2, 0}));
  // Plane just above the box.
  EXPECT_FALSE(TriangleBoxOverlap({0, 0, 0}, h, {-2, -2, 0.6}, {2, -2, 0.6}, {0, 2, 0.6}));
  // Box near the triangle's hypotenuse but outside it: only an edge axis separates them.
  EXPECT_FALSE(TriangleBoxOverlap({1.2, 1.2, 0}, {0.1, 0.1, 0.1}, {0, 0, 0}, {2, 0, 0}, {0, 2, 0}));
  EXPECT_TRUE(TriangleBoxOverlap({0.9, 0.9, 0}, {0.1, 0.1, 0.1}, {0, 0, 0}, {2, 0, 0}, {0, 2, 0}));
  // Tiny triangle fully inside.
  EXPECT_TRUE(TriangleBoxOverlap({0, 0, 0}, h, {0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0.1}));
}

// Against sampling: if any point of the triangle is inside the box they must overlap.
TEST(TriangleBoxOverlap, NeverMissesASampledContact) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5), w(0, 1);
  const Vector3d h(0.5, 0.5, 0.5);
  int contacts = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    bool inside = false;
    for (int s = 0; s < 200 && !inside; ++s) {
      double r1 = std::sqrt(w(rng)), r2 = w(rng);
      const Vector3d p = (1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c;
      inside = (p.cwiseAbs().array() <= h.array()).all();
    }
    if (inside) {
      ++contacts;
      EXPECT_TRUE(TriangleBoxOverlap(Vector3d::Zero(), h, a, b, c));
    }
  }
  EXPECT_GT(contacts, 100);
}

}  // namespace
}  // namespace covplan::internal
