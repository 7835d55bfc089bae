#include "core/viewpoints/target_index.h"

#include <algorithm>
#include <cmath>

namespace covplan {
namespace {

constexpr double kMaxCells = 32'000'000;

}  // namespace

TargetIndex::TargetIndex(const std::vector<TargetPoint>& targets, double cell_m)
    : targets_(targets), cell_m_(cell_m) {
  if (targets.empty()) return;
  double max[3];
  for (int a = 0; a < 3; ++a) min_[a] = max[a] = targets[0].position[a];
  for (const auto& t : targets) {
    for (int a = 0; a < 3; ++a) {
      min_[a] = std::min<double>(min_[a], t.position[a]);
      max[a] = std::max<double>(max[a], t.position[a]);
    }
  }
  // A model spread over kilometres would need billions of cells: coarser cells then.
  for (int doublings = 0; doublings < 40; ++doublings) {  // bounded: NaN extents never fit
    double cells = 1;
    for (int a = 0; a < 3; ++a) cells *= std::floor((max[a] - min_[a]) / cell_m_) + 1;
    if (cells <= kMaxCells) break;
    cell_m_ *= 2;
  }
  for (int a = 0; a < 3; ++a) n_[a] = static_cast<int>((max[a] - min_[a]) / cell_m_) + 1;
  std::vector<uint32_t> cell_of(targets.size());
  cell_start_.assign(static_cast<size_t>(n_[0]) * n_[1] * n_[2] + 1, 0);
  for (size_t i = 0; i < targets.size(); ++i) {
    int c[3];
    for (int a = 0; a < 3; ++a) {
      c[a] = std::min(n_[a] - 1, static_cast<int>((targets[i].position[a] - min_[a]) / cell_m_));
    }
    cell_of[i] = static_cast<uint32_t>((static_cast<size_t>(c[2]) * n_[1] + c[1]) * n_[0] + c[0]);
    ++cell_start_[cell_of[i] + 1];
  }
  for (size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  ids_.resize(targets.size());
  std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (size_t i = 0; i < targets.size(); ++i) ids_[fill[cell_of[i]]++] = static_cast<uint32_t>(i);
  points_.resize(targets.size());
  for (size_t k = 0; k < ids_.size(); ++k) {
    points_[k] = {targets[ids_[k]].position, targets[ids_[k]].normal};
  }
}

}  // namespace covplan
