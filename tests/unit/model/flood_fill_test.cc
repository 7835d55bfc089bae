#include "core/model/internal/flood_fill.h"

#include <gtest/gtest.h>

#include <deque>
#include <random>

namespace covplan::internal {
namespace {

// The scanline fill must reach exactly what a plain voxel-by-voxel BFS reaches.
TEST(FloodFill, MatchesBreadthFirstSearchOnRandomGrids) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3i dims(1 + rng() % 150, 1 + rng() % 20, 1 + rng() % 12);
    const double density = 0.2 + 0.05 * (trial % 8);
    VoxelBits blocked(dims);
    std::bernoulli_distribution wall(density);
    for (int k = 0; k < dims.z(); ++k)
      for (int j = 0; j < dims.y(); ++j)
        for (int i = 0; i < dims.x(); ++i)
          if (wall(rng)) blocked.Set(i, j, k);
    const std::vector<Eigen::Vector3i> seeds = {
        {0, 0, 0}, {dims.x() / 2, dims.y() / 2, dims.z() / 2}, {dims.x() - 1, 0, dims.z() - 1}};
    const VoxelBits fast = FloodFill(blocked, seeds);

    std::vector<char> seen(static_cast<size_t>(dims.prod()), 0);
    auto id = [&](const Eigen::Vector3i& v) {
      return (v.z() * dims.y() + v.y()) * dims.x() + v.x();
    };
    std::deque<Eigen::Vector3i> queue;
    for (const auto& s : seeds) {
      if (!blocked.Get(s.x(), s.y(), s.z()) && !seen[id(s)]) {
        seen[id(s)] = 1;
        queue.push_back(s);
      }
    }
    while (!queue.empty()) {
      const Eigen::Vector3i v = queue.front();
      queue.pop_front();
      for (int axis = 0; axis < 3; ++axis) {
        for (int step : {-1, 1}) {
          Eigen::Vector3i n = v;
          n[axis] += step;
          if ((n.array() < 0).any() || (n.array() >= dims.array()).any()) continue;
          if (blocked.Get(n.x(), n.y(), n.z()) || seen[id(n)]) continue;
          seen[id(n)] = 1;
          queue.push_back(n);
        }
      }
    }
    size_t mismatches = 0, reached = 0;
    for (int k = 0; k < dims.z(); ++k)
      for (int j = 0; j < dims.y(); ++j)
        for (int i = 0; i < dims.x(); ++i) {
          const bool expected = seen[id({i, j, k})];
          reached += expected;
          mismatches += fast.Get(i, j, k) != expected;
        }
    EXPECT_EQ(mismatches, 0u) << "trial " << trial << " dims " << dims.transpose();
    if (trial == 0) {
      EXPECT_GT(reached, 0u);
    }
  }
}

}  // namespace
}  // namespace covplan::internal
