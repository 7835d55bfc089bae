// Obstacles the robot observed while executing a plan (paper §III-F: "during execution, a 2D
// occupancy map is created"), as points in a hash grid of x-y cells. Unknown space is free, as
// in the paper. Points keep their height, so each storey sees only its own obstacles.
#ifndef COVPLAN_CORE_EXECUTION_OBSTACLE_MAP_H_
#define COVPLAN_CORE_EXECUTION_OBSTACLE_MAP_H_

#include <Eigen/Core>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace covplan {

class ObstacleMap {
 public:
  explicit ObstacleMap(float cell_m = 0.1f) : cell_m_(cell_m) {}

  void Add(const Eigen::Vector3f& point);
  size_t size() const { return count_; }
  std::vector<Eigen::Vector3f> All() const;

  // True when an obstacle point lies inside the rectangle (centre, heading yaw, length along
  // the heading, width across) within [z_floor, z_floor + height] of the robot's floor.
  bool Blocks(const Eigen::Vector3f& centre, float yaw_rad, float length_m, float width_m,
              float height_m) const;
  // The obstacle points within radius_m (x-y) of p and the same height band.
  std::vector<Eigen::Vector3f> Near(const Eigen::Vector3f& p, float radius_m, float height_m) const;

 private:
  uint64_t Key(int64_t x, int64_t y) const {
    return (static_cast<uint64_t>(x) << 32) ^ static_cast<uint64_t>(y & 0xffffffff);
  }
  float cell_m_;
  size_t count_ = 0;
  std::unordered_map<uint64_t, std::vector<Eigen::Vector3f>> cells_;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_EXECUTION_OBSTACLE_MAP_H_
