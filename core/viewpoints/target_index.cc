#include "core/viewpoints/target_index.h"

#include <algorithm>
#include <cmath>

namespace covplan {

TargetIndex::TargetIndex(const std::vector<TargetPoint>& targets, double cell_m)
    : targets_(targets), cell_m_(cell_m) {
  if (targets.empty()) return;
  double max_x = targets[0].position.x(), max_y = targets[0].position.y();
  min_x_ = max_x;
  min_y_ = max_y;
  for (const auto& t : targets) {
    min_x_ = std::min<double>(min_x_, t.position.x());
    min_y_ = std::min<double>(min_y_, t.position.y());
    max_x = std::max<double>(max_x, t.position.x());
    max_y = std::max<double>(max_y, t.position.y());
  }
  nx_ = static_cast<int>((max_x - min_x_) / cell_m_) + 1;
  ny_ = static_cast<int>((max_y - min_y_) / cell_m_) + 1;
  std::vector<uint32_t> cell_of(targets.size());
  cell_start_.assign(static_cast<size_t>(nx_) * ny_ + 1, 0);
  for (size_t i = 0; i < targets.size(); ++i) {
    const int x = std::min(nx_ - 1, static_cast<int>((targets[i].position.x() - min_x_) / cell_m_));
    const int y = std::min(ny_ - 1, static_cast<int>((targets[i].position.y() - min_y_) / cell_m_));
    cell_of[i] = static_cast<uint32_t>(y * nx_ + x);
    ++cell_start_[cell_of[i] + 1];
  }
  for (size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  ids_.resize(targets.size());
  std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t i = 0; i < targets.size(); ++i) ids_[fill[cell_of[i]]++] = static_cast<uint32_t>(i);
}

}  // namespace covplan
