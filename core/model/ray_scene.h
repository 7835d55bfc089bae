// RayScene: an Embree 3 BVH over the original triangles, for exact occlusion tests (paper
// §III-C casts rays in the OctoMap; exact triangles are both faster and free of voxel error).
//
// Debian's Embree 3.13 is built with ray masks: every ray sets mask = 0xFFFFFFFF, or nothing
// is ever hit. Queries are thread-safe (Embree scenes are read-only after commit).
#ifndef COVPLAN_CORE_MODEL_RAY_SCENE_H_
#define COVPLAN_CORE_MODEL_RAY_SCENE_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>

#include "absl/status/statusor.h"
#include "core/model/triangle_mesh.h"

namespace covplan {

class RayScene {
 public:
  static absl::StatusOr<std::unique_ptr<RayScene>> Build(const TriangleMesh& mesh);
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  // True when a triangle lies on the segment from `from` to `to`, ignoring the last
  // end_epsilon_m before `to` (the target's own surface).
  bool Occluded(const Eigen::Vector3f& from, const Eigen::Vector3f& to,
                float end_epsilon_m = 0.01f) const;
  // Occluded() for many targets seen from one origin, traced as one coherent ray stream
  // (rtcOccluded1M): rays from a common origin share BVH traversal. occluded[i] is set to 1 or 0.
  void OccludedFrom(const Eigen::Vector3f& origin, const Eigen::Vector3f* targets, size_t count,
                    float end_epsilon_m, uint8_t* occluded) const;
  // Distance to the first hit along the unit direction, or a negative value for none.
  float FirstHit(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction,
                 float max_distance_m, unsigned* triangle = nullptr) const;

 private:
  RayScene() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_MODEL_RAY_SCENE_H_
