// A uniform 2-D grid over the targets' x-y positions (buildings are flat: a column of cells
// holds every storey), so a candidate tests only the targets within the sensor's max range
// instead of all of them (the original tested every pair).
#ifndef COVPLAN_CORE_VIEWPOINTS_TARGET_INDEX_H_
#define COVPLAN_CORE_VIEWPOINTS_TARGET_INDEX_H_

#include <cstdint>
#include <vector>

#include "core/model/target_set.h"

namespace covplan {

class TargetIndex {
 public:
  TargetIndex(const std::vector<TargetPoint>& targets, double cell_m);

  // Calls f(target_index) for every target within radius_m (3-D distance) of p, in
  // increasing index order within each cell (cells in row order): deterministic.
  template <typename F>
  void ForEachWithin(const Eigen::Vector3f& p, float radius_m, F&& f) const;

 private:
  const std::vector<TargetPoint>& targets_;
  double cell_m_;
  double min_x_ = 0, min_y_ = 0;
  int nx_ = 0, ny_ = 0;
  std::vector<uint32_t> cell_start_;  // CSR: targets of cell c are ids_[start[c], start[c+1])
  std::vector<uint32_t> ids_;
};

template <typename F>
void TargetIndex::ForEachWithin(const Eigen::Vector3f& p, float radius_m, F&& f) const {
  if (nx_ == 0) return;
  const int x0 = std::max(0, static_cast<int>((p.x() - radius_m - min_x_) / cell_m_));
  const int x1 = std::min(nx_ - 1, static_cast<int>((p.x() + radius_m - min_x_) / cell_m_));
  const int y0 = std::max(0, static_cast<int>((p.y() - radius_m - min_y_) / cell_m_));
  const int y1 = std::min(ny_ - 1, static_cast<int>((p.y() + radius_m - min_y_) / cell_m_));
  const float r2 = radius_m * radius_m;
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const int c = y * nx_ + x;
      for (uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
        const uint32_t id = ids_[k];
        if ((targets_[id].position - p).squaredNorm() <= r2) f(id);
      }
    }
  }
}

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_TARGET_INDEX_H_
