// TargetGrid: a uniform 3-D grid of cubic cells over the box of a target set, with cells
// numbered in z, y, x order. It finds a point's cell and the cells whose box lies within a
// radius of a point. Both the target index (target_index.h) and the plan's work estimate
// (plan_options.h) stand on it.
//
// Plain data; safe to read from several threads.
#ifndef COVPLAN_CORE_VIEWPOINTS_TARGET_GRID_H_
#define COVPLAN_CORE_VIEWPOINTS_TARGET_GRID_H_

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "core/model/target_set.h"

namespace covplan {

struct TargetGrid {
  double min[3] = {0, 0, 0};
  double cell_m = 1;
  int n[3] = {0, 0, 0};  // cells per axis; all 0 for no targets

  // Cells of cell_m over the targets' box, or a power-of-two multiple of it where the box is so
  // large that the grid would exceed max_cells (a model spread over kilometres).
  static TargetGrid Over(const std::vector<TargetPoint>& targets, double cell_m, double max_cells) {
    TargetGrid g;
    g.cell_m = cell_m;
    if (targets.empty()) return g;
    double max[3];
    for (int a = 0; a < 3; ++a) g.min[a] = max[a] = targets[0].position[a];
    for (const auto& t : targets) {
      for (int a = 0; a < 3; ++a) {
        g.min[a] = std::min<double>(g.min[a], t.position[a]);
        max[a] = std::max<double>(max[a], t.position[a]);
      }
    }
    for (int doublings = 0; doublings < 40; ++doublings) {  // bounded: NaN extents never fit
      double cells = 1;
      for (int a = 0; a < 3; ++a) cells *= std::floor((max[a] - g.min[a]) / g.cell_m) + 1;
      if (cells <= max_cells) break;
      g.cell_m *= 2;
    }
    for (int a = 0; a < 3; ++a) {
      g.n[a] =
          static_cast<int>(std::min(max_cells, std::floor((max[a] - g.min[a]) / g.cell_m) + 1));
    }
    return g;
  }

  size_t cell_count() const { return static_cast<size_t>(n[0]) * n[1] * n[2]; }
  size_t Index(int x, int y, int z) const { return (static_cast<size_t>(z) * n[1] + y) * n[0] + x; }
  // The cell coordinate along axis a of the cell holding v (clamped into the grid).
  int Coordinate(double v, int a) const {
    const double q = std::floor((v - min[a]) / cell_m);
    return static_cast<int>(std::clamp(std::isfinite(q) ? q : 0.0, 0.0, n[a] - 1.0));
  }
  size_t CellOf(const Eigen::Vector3f& p) const {
    return Index(Coordinate(p.x(), 0), Coordinate(p.y(), 1), Coordinate(p.z(), 2));
  }

  // Calls f(cell) for every cell whose box lies within radius_m of p, in z, y, x order.
  template <typename F>
  void ForEachCellWithin(const Eigen::Vector3f& p, float radius_m, F&& f) const {
    if (n[0] == 0) return;
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = Coordinate(static_cast<double>(p[a]) - radius_m, a);
      hi[a] = Coordinate(static_cast<double>(p[a]) + radius_m, a);
    }
    const double r2 = static_cast<double>(radius_m) * radius_m;
    for (int z = lo[2]; z <= hi[2]; ++z) {
      for (int y = lo[1]; y <= hi[1]; ++y) {
        for (int x = lo[0]; x <= hi[0]; ++x) {
          const int cell[3] = {x, y, z};
          double d2 = 0;  // squared distance from p to the cell's box
          for (int a = 0; a < 3; ++a) {
            const double b0 = min[a] + cell[a] * cell_m, b1 = b0 + cell_m;
            const double d = p[a] < b0 ? b0 - p[a] : (p[a] > b1 ? p[a] - b1 : 0.0);
            d2 += d * d;
          }
          if (d2 <= r2) f(Index(x, y, z));
        }
      }
    }
  }
};

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_TARGET_GRID_H_
