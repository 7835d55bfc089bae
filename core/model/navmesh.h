// NavMesh: the robot-sized navigation mesh of the complete model (Recast/Detour), all storeys
// in one tiled mesh (paper §III-A uses a mesh map with height-difference and inflation layers;
// Recast's agent radius, height, climb and slope play those roles).
//
// Frames: our model frame is Z up; Recast is Y up. Internally p_rc = (x, z, -y), a rotation,
// so triangle winding (and so walkability from normals) is preserved. Every coordinate in
// this interface is in the model frame.
//
// Thread safety: const methods may be called from many threads (each makes its own query).
#ifndef COVPLAN_CORE_MODEL_NAVMESH_H_
#define COVPLAN_CORE_MODEL_NAVMESH_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

class dtNavMesh;
class dtNavMeshQuery;

namespace covplan {

struct NavAgent {
  double radius_m = 0.3;
  double height_m = 1.0;
  double max_step_m = 0.2;
  double max_slope_deg = 30.0;
};

struct NavPoint {
  uint64_t polygon = 0;
  Eigen::Vector3f position;  // on the navmesh surface
};

struct NavPolygon {
  uint64_t ref = 0;
  std::vector<Eigen::Vector3f> vertices;  // model frame, boundary in order
  double area_m2 = 0.0;                   // horizontal projection
  Eigen::Vector3f centroid;
};

// A graph for shortest paths on the navmesh: nodes are polygon vertices and portal points
// (both ends and the middle of every edge shared with a neighbour, also across tiles); within
// a convex polygon every node sees every other, so each polygon's nodes form a clique with
// straight-line weights. Caller points are appended as the last nodes, joined to the nodes of
// their polygon (and to other points in it). Shortest paths in it are an upper bound on the
// geodesic distance that is tight where paths bend at polygon corners (shortest paths in a
// polygonal domain bend only at reflex boundary vertices, which are polygon vertices).
struct NavGraph {
  std::vector<Eigen::Vector3f> nodes;
  std::vector<uint32_t> adjacency_start;  // CSR, size nodes + 1
  std::vector<uint32_t> adjacency;
  std::vector<float> weight_m;
  size_t point_base = 0;  // node index of the first caller point
};

inline Eigen::Vector3f ToRecast(const Eigen::Vector3f& p) { return {p.x(), p.z(), -p.y()}; }
inline Eigen::Vector3f FromRecast(const float* r) { return {r[0], -r[2], r[1]}; }

// The flag of every walkable polygon (Recast's polygon flags; closed polygons have none).
inline constexpr unsigned short kNavWalkableFlag = 1;

class NavMesh {
 public:
  ~NavMesh();
  NavMesh(const NavMesh&) = delete;
  NavMesh& operator=(const NavMesh&) = delete;

  // Takes the serialized Detour tile blobs (as dtCreateNavMeshData made them).
  static absl::StatusOr<std::unique_ptr<NavMesh>> FromTiles(const NavAgent& agent,
                                                            const float origin_rc[3],
                                                            float tile_width_m,
                                                            std::vector<std::string> tiles);

  // Queries over a Detour mesh that someone else owns and changes (the execution stage's tile
  // cache, core/execution/obstacle_navmesh.h); it must outlive the view. Not serialisable,
  // and, unlike a navmesh of its own, for one thread at a time.
  static std::unique_ptr<NavMesh> Over(const NavAgent& agent, dtNavMesh* mesh);

  // Nearest navmesh point within tolerance_m (horizontally and vertically); NotFound naming
  // the point and its distance to the nearest traversable floor otherwise.
  absl::StatusOr<NavPoint> Snap(const Eigen::Vector3f& p, double tolerance_m) const;

  // Polygons connected to `start` (including it), sorted.
  std::vector<uint64_t> ReachableFrom(uint64_t start) const;
  bool Connected(uint64_t a, uint64_t b) const;

  std::vector<NavPolygon> Polygons() const;
  // `count` points uniformly distributed by surface area over the given polygons, seeded;
  // heights from Detour's detail mesh (getPolyHeight).
  std::vector<NavPoint> SampleByArea(const std::vector<uint64_t>& polygons, size_t count,
                                     uint64_t seed) const;
  double Area(const std::vector<uint64_t>& polygons) const;

  NavGraph Graph(const std::vector<NavPoint>& points) const;
  // The shortest straight-line path Detour finds from a to b (A* over polygons, then the funnel
  // algorithm); NotFound when b cannot be reached from a (never a straight line through walls).
  absl::StatusOr<std::vector<Eigen::Vector3f>> StraightPath(const NavPoint& a,
                                                            const NavPoint& b) const;
  size_t polygon_count() const;
  size_t tile_count() const { return tiles_.size(); }
  const NavAgent& agent() const { return agent_; }
  const dtNavMesh* detour() const { return mesh_; }

  std::string Serialize() const;
  static absl::StatusOr<std::unique_ptr<NavMesh>> Deserialize(const std::string& bytes);

 private:
  NavMesh() = default;
  NavAgent agent_;
  float origin_rc_[3] = {0, 0, 0};
  float tile_width_m_ = 0;
  std::vector<std::string> tiles_;  // owned copies; Detour references them (no DT_TILE_FREE_DATA)
  dtNavMesh* mesh_ = nullptr;
  bool owns_mesh_ = true;
  // Over() views are used by one thread (their owner's): one query serves every path.
  mutable std::unique_ptr<dtNavMeshQuery> view_query_;
  mutable int view_query_nodes_ = 0;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_NAVMESH_H_
