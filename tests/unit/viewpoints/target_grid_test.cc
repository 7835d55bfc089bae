// TargetGrid: a point's cell, and the cells within a radius, against a brute-force check of
// every cell's box.
#include "core/viewpoints/target_grid.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace covplan {
namespace {

std::vector<TargetPoint> RandomTargets(std::mt19937& rng, size_t n, float extent_m) {
  std::uniform_real_distribution<float> u(-extent_m, extent_m);
  std::vector<TargetPoint> targets(n);
  for (auto& t : targets) {
    t.position = {u(rng), u(rng), 0.3f * u(rng)};
    t.normal = Eigen::Vector3f::UnitZ();
  }
  return targets;
}

TEST(TargetGrid, CellsWithinARadiusAreExactlyTheBoxesInReach) {
  std::mt19937 rng(5);
  const std::vector<TargetPoint> targets = RandomTargets(rng, 500, 12);
  const TargetGrid g = TargetGrid::Over(targets, 1.0, 1e6);
  ASSERT_EQ(g.cell_m, 1.0);
  for (const auto& t : targets) {
    const size_t c = g.CellOf(t.position);
    ASSERT_LT(c, g.cell_count());
    const int x = static_cast<int>(c % g.n[0]), y = static_cast<int>(c / g.n[0] % g.n[1]);
    const int z = static_cast<int>(c / g.n[0] / g.n[1]);
    const int cell[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {  // the point lies in its cell's box (the far faces included)
      EXPECT_GE(t.position[a], g.min[a] + cell[a] * g.cell_m - 1e-4);
      EXPECT_LE(t.position[a], g.min[a] + (cell[a] + 1) * g.cell_m + 1e-4);
    }
  }
  std::uniform_real_distribution<float> u(-20, 20);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3f p(u(rng), u(rng), u(rng) * 0.3f);
    const float r = 2.0f + k % 7;
    std::vector<char> got(g.cell_count(), 0);
    size_t previous = 0;
    bool first = true;
    g.ForEachCellWithin(p, r, [&](size_t c) {
      EXPECT_TRUE(first || c > previous) << "cells in z, y, x order, each once";
      first = false;
      previous = c;
      got[c] = 1;
    });
    for (int z = 0; z < g.n[2]; ++z) {
      for (int y = 0; y < g.n[1]; ++y) {
        for (int x = 0; x < g.n[0]; ++x) {
          const int cell[3] = {x, y, z};
          double d2 = 0;
          for (int a = 0; a < 3; ++a) {
            const double b0 = g.min[a] + cell[a] * g.cell_m, b1 = b0 + g.cell_m;
            const double d = p[a] < b0 ? b0 - p[a] : (p[a] > b1 ? p[a] - b1 : 0.0);
            d2 += d * d;
          }
          EXPECT_EQ(got[g.Index(x, y, z)], d2 <= static_cast<double>(r) * r ? 1 : 0)
              << x << " " << y << " " << z;
        }
      }
    }
  }
}

TEST(TargetGrid, AFarStrayPointCoarsensTheGridInsteadOfOverflowingIt) {
  std::mt19937 rng(6);
  std::vector<TargetPoint> targets = RandomTargets(rng, 100, 10);
  TargetPoint stray;
  stray.position = {3e7f, -3e7f, 1e6f};  // a vertex at 30,000 km
  stray.normal = Eigen::Vector3f::UnitZ();
  targets.push_back(stray);
  const TargetGrid g = TargetGrid::Over(targets, 1.0, 1e6);
  EXPECT_LE(static_cast<double>(g.cell_count()), 1e6);
  EXPECT_GT(g.cell_m, 1.0);
  for (const auto& t : targets) EXPECT_LT(g.CellOf(t.position), g.cell_count());
  // A point far outside still gets a cell, and a huge radius covers the grid without overflow.
  EXPECT_LT(g.CellOf(Eigen::Vector3f(-1e30f, 1e30f, 0)), g.cell_count());
  size_t visited = 0;
  g.ForEachCellWithin(Eigen::Vector3f::Zero(), 1e9f, [&](size_t) { ++visited; });
  EXPECT_EQ(visited, g.cell_count());
  EXPECT_EQ(TargetGrid::Over({}, 1.0, 1e6).cell_count(), 0u);
}

}  // namespace
}  // namespace covplan
