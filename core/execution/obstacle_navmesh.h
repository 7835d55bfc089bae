// The navmesh the execution stage replans on: the model's walkable floor for the plan's robot,
// kept by Detour's tile cache (DetourTileCache) so that obstacles the robot reports are cut out
// at their real size and only the tiles they touch are rebuilt (paper §III-F replans on a 2D
// map of the obstacles seen; this is that map joined with the navmesh).
//
//   NavLayers (core/model/nav_layers.h: built by the model stage, shared by every session)
//      --ObstacleNavMesh::Create--> a session's own dtTileCache + dtNavMesh
//     --AddCylinder / Remove + Update (obstacles marked unwalkable, touched tiles rebuilt:
//     regions, contours, polygons)--> navmesh() for Snap and StraightPath
//
// Obstacles are not grown by the robot radius here (the layers are eroded already, and an
// obstacle is marked after erosion): the caller gives each obstacle its size plus the radius.
//
// Thread safety: an ObstacleNavMesh is used by one thread at a time (one per robot session);
// the NavLayers it reads may be shared by any number of them.
#ifndef COVPLAN_CORE_EXECUTION_OBSTACLE_NAVMESH_H_
#define COVPLAN_CORE_EXECUTION_OBSTACLE_NAVMESH_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/nav_layers.h"
#include "core/model/navmesh.h"

class dtTileCache;

namespace covplan {

class ObstacleNavMesh {
 public:
  // Up to max_obstacles obstacles at once (Detour's tile cache is sized for them up front).
  static absl::StatusOr<std::unique_ptr<ObstacleNavMesh>> Create(
      std::shared_ptr<const NavLayers> layers, int max_obstacles = 1024);
  ~ObstacleNavMesh();
  ObstacleNavMesh(const ObstacleNavMesh&) = delete;
  ObstacleNavMesh& operator=(const ObstacleNavMesh&) = delete;

  // A vertical cylinder of floor the robot's centre may not enter: centre (x, y), radius, and
  // the floor heights it covers, [z_min, z_max]. ResourceExhausted past max_obstacles.
  // Takes effect at the next Update().
  absl::StatusOr<uint32_t> AddCylinder(const Eigen::Vector3f& centre, float radius_m, float z_min,
                                       float z_max);
  absl::Status Remove(uint32_t id);
  // Rebuilds the tiles the obstacles added or removed since the last Update touch.
  absl::Status Update();
  size_t obstacle_count() const { return count_; }

  // The walkable floor with the obstacles cut out, as of the last Update().
  const NavMesh& navmesh() const { return *view_; }

 private:
  ObstacleNavMesh() = default;
  absl::Status Flush();  // runs the tile cache until it has no request or tile left to do
  struct Parts;
  std::shared_ptr<const NavLayers> layers_;
  std::unique_ptr<Parts> parts_;
  dtTileCache* cache_ = nullptr;
  std::unique_ptr<NavMesh> view_;
  size_t count_ = 0;
  int queued_ = 0;  // requests since the last flush
};

}  // namespace covplan

#endif  // COVPLAN_CORE_EXECUTION_OBSTACLE_NAVMESH_H_
