// A uniform 3-D grid over the targets, so a candidate tests only the targets within the
// sensor's max range instead of all of them (the original tested every pair), and the
// occlusion cull (visibility.h) can take a cell's targets together. Each cell's positions and
// normals are kept in cell order beside its ids, so a pass over a cell reads memory in order
// (the targets of a cell lie far apart in the target list).
//
// Immutable after construction; safe to read from several threads. Refers to `targets`, which
// must outlive it.
#ifndef COVPLAN_CORE_VIEWPOINTS_TARGET_INDEX_H_
#define COVPLAN_CORE_VIEWPOINTS_TARGET_INDEX_H_

#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/model/target_set.h"
#include "core/viewpoints/target_grid.h"

namespace covplan {

class TargetIndex {
 public:
  struct CellPoint {
    Eigen::Vector3f position;
    Eigen::Vector3f normal;
  };

  // Cells are cell_m on a side, or a power-of-two multiple of it where the targets spread so
  // far that the grid would exceed 32 M cells.
  TargetIndex(const std::vector<TargetPoint>& targets, double cell_m);
  double cell_m() const { return grid_.cell_m; }
  size_t cell_count() const { return cell_start_.size() - 1; }
  // The targets of one cell, ascending.
  const uint32_t* cell_begin(size_t cell) const { return ids_.data() + cell_start_[cell]; }
  size_t cell_size(size_t cell) const { return cell_start_[cell + 1] - cell_start_[cell]; }
  // The same targets' positions and normals, in the same order.
  const CellPoint* cell_points(size_t cell) const { return points_.data() + cell_start_[cell]; }

  // Calls f(target_index) for every target within radius_m (3-D distance) of p, in
  // increasing index order within each cell (cells in z, y, x order): deterministic.
  template <typename F>
  void ForEachWithin(const Eigen::Vector3f& p, float radius_m, F&& f) const;

  // Calls f(cell, ids, count) once per non-empty cell whose box lies within radius_m of p, with
  // all of the cell's targets (ascending; some may be farther than radius_m), cells in z, y, x
  // order. `cell` is < cell_count().
  template <typename F>
  void ForEachCellWithin(const Eigen::Vector3f& p, float radius_m, F&& f) const;

 private:
  const std::vector<TargetPoint>& targets_;
  TargetGrid grid_;
  std::vector<uint32_t> cell_start_;  // CSR: targets of cell c are ids_[start[c], start[c+1])
  std::vector<uint32_t> ids_;
  std::vector<CellPoint> points_;  // aligned with ids_
};

template <typename F>
void TargetIndex::ForEachCellWithin(const Eigen::Vector3f& p, float radius_m, F&& f) const {
  grid_.ForEachCellWithin(p, radius_m, [&](size_t c) {
    if (cell_start_[c] == cell_start_[c + 1]) return;
    f(c, ids_.data() + cell_start_[c], static_cast<size_t>(cell_start_[c + 1] - cell_start_[c]));
  });
}

template <typename F>
void TargetIndex::ForEachWithin(const Eigen::Vector3f& p, float radius_m, F&& f) const {
  const float r2 = radius_m * radius_m;
  ForEachCellWithin(p, radius_m, [&](size_t, const uint32_t* ids, size_t n) {
    for (size_t k = 0; k < n; ++k) {
      if ((targets_[ids[k]].position - p).squaredNorm() <= r2) f(ids[k]);
    }
  });
}

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_TARGET_INDEX_H_
