// The 3D scene of a plan: plan.glb, glTF 2.0 binary, written with tinygltf. It opens in
// Blender, in three.js (the server's viewer, server/viewer_http.h) and in web BIM viewers.
//
// Node tree (names are the contract; the viewer and tests find nodes by them):
//
//   "covplan plan"            rotation -90 degrees about x: the plan's frame is z up, glTF's
//                             is y up, so a glTF reader shows the building upright and the
//                             coordinates under it stay the plan frame's
//   └ "plan frame"            translation: the bundle's origin offset (model frame = stored
//                             frame + offset), so vertices stay float32-precise far from 0
//     ├ "building storey N"   the model's triangles whose centroid belongs to storey N
//     │                       (StoreyOf), one node per storey; extras {storey, name, height_m}
//     ├ "route"               the route as a LINE_STRIP
//     ├ "stop K"              K = 1, 2, ... in visiting order: a marker at the robot's base,
//     │                       a post up to the sensor and an arrow along the stop's heading
//     │                       (StopHeadingRad, as in the nav2 export); extras {order, storey,
//     │                       reward, visible_target_count, route_distance_m}
//     ├ "targets covered"     target points (POINTS) a chosen stop sees
//     ├ "targets not covered" points some candidate stop sees but no chosen one
//     └ "targets not observable"  points no candidate stop sees
//
// Units metres. Materials are unlit-looking (metallic 0, roughness 1) flat colours, the storey
// maps' palette. Node "covplan plan"'s extras carry {frame_id, stop_count, storey_count,
// covered_point_stride}: a model of more than kMaxScenePoints target points has only every k-th
// of its covered and not-observable points in the scene (all its uncovered ones), k = the stride.
#ifndef COVPLAN_CORE_PLAN_PLAN_SCENE_H_
#define COVPLAN_CORE_PLAN_PLAN_SCENE_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/model_bundle.h"
#include "core/plan/plan_builder.h"

namespace covplan {

inline constexpr size_t kMaxScenePoints = 1'500'000;

// The plan.glb bytes. `seen[t]`: some candidate stop sees target t (VisibilitySets::Seen).
// Covered and not-observable points are thinned past `max_points` targets.
absl::StatusOr<std::string> EncodePlanGlb(const ModelBundle& bundle, const PlanResult& plan,
                                          const std::vector<char>& seen,
                                          size_t max_points = kMaxScenePoints);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_PLAN_SCENE_H_
