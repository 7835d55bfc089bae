// Obstacles the robot observed while executing a plan (paper §III-F: "during execution, a 2D
// occupancy map is created"): at most one point per cell of cell_m x cell_m x cell_m (the first
// seen there), when it was last seen, and the id of its cut in the execution navmesh. Unknown
// space is free, as in the paper. Points keep their height, so each storey sees only its own
// obstacles: a point at height z blocks the floors in [z - robot height, z].
//
// Thread safety: none; one map per robot session.
#ifndef COVPLAN_CORE_EXECUTION_OBSTACLE_MAP_H_
#define COVPLAN_CORE_EXECUTION_OBSTACLE_MAP_H_

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <functional>
#include <unordered_map>
#include <vector>

namespace covplan {

struct ObstaclePoint {
  Eigen::Vector3f point;
  double seen_s = 0;
  uint32_t cut = 0;      // ObstacleNavMesh id, 0 while not cut
  bool blocks = true;    // false: over no floor, or low enough to step over (kept, not cut)
  uint64_t seen_in = 0;  // the caller's update counter when last seen
  bool judged = false;   // blocks (and cut) decided: false for a point not looked at yet
};

class ObstacleMap {
 public:
  explicit ObstacleMap(float cell_m = 0.1f) : cell_m_(cell_m) {}

  // Records p as seen at time_s; returns the cell's entry and whether the cell is new.
  std::pair<ObstaclePoint*, bool> Add(const Eigen::Vector3f& p, double seen_s,
                                      uint64_t seen_in = 0);
  size_t size() const { return count_; }
  std::vector<Eigen::Vector3f> All() const;
  void ForEach(const std::function<void(ObstaclePoint&)>& f);
  // Removes the entries `drop` says so of, passing each to `removed` first.
  void RemoveIf(const std::function<bool(const ObstaclePoint&)>& drop,
                const std::function<void(const ObstaclePoint&)>& removed);

  // A cut point in p's x-y cell within dz_m of p's height, or null.
  const ObstaclePoint* CutNear(const Eigen::Vector3f& p, float dz_m) const;

  // True when a blocking obstacle point lies within radius_m (x-y) of floor point p and blocks p's
  // floor for a robot of height_m.
  bool Blocks(const Eigen::Vector3f& p, float radius_m, float height_m) const;

 private:
  uint64_t Key(int64_t x, int64_t y) const {
    return (static_cast<uint64_t>(x) << 32) ^ static_cast<uint64_t>(y & 0xffffffff);
  }
  int64_t Cell(float v) const { return static_cast<int64_t>(std::floor(v / cell_m_)); }
  float cell_m_;
  size_t count_ = 0;
  // x-y cell -> its points, one per height cell.
  std::unordered_map<uint64_t, std::vector<ObstaclePoint>> cells_;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_EXECUTION_OBSTACLE_MAP_H_
