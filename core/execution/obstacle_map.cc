#include "core/execution/obstacle_map.h"

#include <algorithm>

namespace covplan {

std::pair<ObstaclePoint*, bool> ObstacleMap::Add(const Eigen::Vector3f& p, double seen_s,
                                                 uint64_t seen_in) {
  auto& column = cells_[Key(Cell(p.x()), Cell(p.y()))];
  for (auto& o : column) {
    if (Cell(o.point.z()) == Cell(p.z())) {
      o.seen_s = std::max(o.seen_s, seen_s);
      o.seen_in = seen_in;
      return {&o, false};
    }
  }
  column.push_back({p, seen_s, 0, true, seen_in, false});
  ++count_;
  return {&column.back(), true};
}

std::vector<Eigen::Vector3f> ObstacleMap::All() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(count_);
  for (const auto& [key, column] : cells_) {
    for (const auto& o : column) out.push_back(o.point);
  }
  return out;
}

void ObstacleMap::ForEach(const std::function<void(ObstaclePoint&)>& f) {
  for (auto& [key, column] : cells_) {
    for (auto& o : column) f(o);
  }
}

void ObstacleMap::RemoveIf(const std::function<bool(const ObstaclePoint&)>& drop,
                           const std::function<void(const ObstaclePoint&)>& removed) {
  for (auto it = cells_.begin(); it != cells_.end();) {
    auto& column = it->second;
    for (size_t i = 0; i < column.size();) {
      if (drop(column[i])) {
        removed(column[i]);
        column[i] = column.back();
        column.pop_back();
        --count_;
      } else {
        ++i;
      }
    }
    it = column.empty() ? cells_.erase(it) : std::next(it);
  }
}

const ObstaclePoint* ObstacleMap::CutNear(const Eigen::Vector3f& p, float dz_m) const {
  auto it = cells_.find(Key(Cell(p.x()), Cell(p.y())));
  if (it == cells_.end()) return nullptr;
  for (const auto& o : it->second) {
    if (o.cut != 0 && std::abs(o.point.z() - p.z()) <= dz_m) return &o;
  }
  return nullptr;
}

bool ObstacleMap::Blocks(const Eigen::Vector3f& p, float radius_m, float height_m) const {
  for (int64_t x = Cell(p.x() - radius_m); x <= Cell(p.x() + radius_m); ++x) {
    for (int64_t y = Cell(p.y() - radius_m); y <= Cell(p.y() + radius_m); ++y) {
      auto it = cells_.find(Key(x, y));
      if (it == cells_.end()) continue;
      for (const auto& o : it->second) {
        const Eigen::Vector3f& q = o.point;
        if (!o.blocks) continue;
        if (q.z() < p.z() || q.z() > p.z() + height_m) continue;  // another storey
        if (std::hypot(q.x() - p.x(), q.y() - p.y()) < radius_m) return true;
      }
    }
  }
  return false;
}

}  // namespace covplan
