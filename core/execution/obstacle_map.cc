#include "core/execution/obstacle_map.h"

#include <cmath>

namespace covplan {

void ObstacleMap::Add(const Eigen::Vector3f& p) {
  const auto x = static_cast<int64_t>(std::floor(p.x() / cell_m_));
  const auto y = static_cast<int64_t>(std::floor(p.y() / cell_m_));
  cells_[Key(x, y)].push_back(p);
  ++count_;
}

std::vector<Eigen::Vector3f> ObstacleMap::All() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(count_);
  for (const auto& [key, points] : cells_) out.insert(out.end(), points.begin(), points.end());
  return out;
}

std::vector<Eigen::Vector3f> ObstacleMap::Near(const Eigen::Vector3f& p, float radius_m,
                                               float height_m) const {
  std::vector<Eigen::Vector3f> out;
  const auto x0 = static_cast<int64_t>(std::floor((p.x() - radius_m) / cell_m_));
  const auto x1 = static_cast<int64_t>(std::floor((p.x() + radius_m) / cell_m_));
  const auto y0 = static_cast<int64_t>(std::floor((p.y() - radius_m) / cell_m_));
  const auto y1 = static_cast<int64_t>(std::floor((p.y() + radius_m) / cell_m_));
  for (int64_t x = x0; x <= x1; ++x) {
    for (int64_t y = y0; y <= y1; ++y) {
      auto it = cells_.find(Key(x, y));
      if (it == cells_.end()) continue;
      for (const auto& q : it->second) {
        if (q.z() < p.z() - 0.3f || q.z() > p.z() + height_m) continue;  // another storey
        if (std::hypot(q.x() - p.x(), q.y() - p.y()) <= radius_m) out.push_back(q);
      }
    }
  }
  return out;
}

bool ObstacleMap::Blocks(const Eigen::Vector3f& c, float yaw, float length, float width,
                         float height) const {
  const float reach = 0.5f * std::hypot(length, width);
  const float cs = std::cos(yaw), sn = std::sin(yaw);
  for (const auto& q : Near(c, reach, height)) {
    const float dx = q.x() - c.x(), dy = q.y() - c.y();
    const float along = cs * dx + sn * dy, across = -sn * dx + cs * dy;
    if (std::abs(along) <= 0.5f * length && std::abs(across) <= 0.5f * width) return true;
  }
  return false;
}

}  // namespace covplan
