#include "core/viewpoints/fibonacci_sphere.h"

#include <gtest/gtest.h>

#include <random>

namespace covplan {
namespace {

// Keinert et al.'s inverse mapping finds the nearest point; check it against brute force on
// 10^5 random directions (ties at equal distance are accepted) and at the poles.
TEST(FibonacciSphere, InverseMappingEqualsBruteForce) {
  for (uint32_t n : {500u, 20000u}) {
    const FibonacciSphere sphere(n);
    std::mt19937 rng(n);
    std::normal_distribution<double> g;
    int mismatches = 0;
    for (int i = 0; i < 100000; ++i) {
      const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      const uint32_t fast = sphere.Nearest(d), slow = sphere.NearestBruteForce(d);
      if (fast != slow &&
          (sphere.Point(fast) - d).squaredNorm() > (sphere.Point(slow) - d).squaredNorm() + 1e-15) {
        ++mismatches;
      }
    }
    EXPECT_EQ(mismatches, 0) << "n = " << n;
    for (const Eigen::Vector3d& pole : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, -1)}) {
      const uint32_t i = sphere.Nearest(pole);
      ASSERT_LT(i, n);  // the listing can return n at the south pole
      EXPECT_EQ(i, sphere.NearestBruteForce(pole));
    }
  }
}

TEST(FibonacciSphere, PointsAreUnitAndSpreadEvenly) {
  const FibonacciSphere sphere(1000);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (uint32_t i = 0; i < sphere.size(); ++i) {
    EXPECT_NEAR(sphere.Point(i).norm(), 1.0, 1e-12);
    sum += sphere.Point(i);
  }
  EXPECT_LT(sum.norm() / sphere.size(), 0.01);
}

}  // namespace
}  // namespace covplan
