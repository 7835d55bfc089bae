#include "core/viewpoints/target_index.h"

namespace covplan {
namespace {

constexpr double kMaxCells = 32'000'000;

}  // namespace

TargetIndex::TargetIndex(const std::vector<TargetPoint>& targets, double cell_m)
    : targets_(targets), grid_(TargetGrid::Over(targets, cell_m, kMaxCells)) {
  cell_start_.assign(grid_.cell_count() + 1, 0);
  if (targets.empty()) return;
  std::vector<uint32_t> cell_of(targets.size());
  for (size_t i = 0; i < targets.size(); ++i) {
    cell_of[i] = static_cast<uint32_t>(grid_.CellOf(targets[i].position));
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
