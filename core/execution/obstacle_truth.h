// The independent answer to "which stops could a robot still reach with these boxes in the
// building?", for the scenario benchmark (bench/obstacle_scenarios.cc) and the simulator's
// check of the server (covplan-robot simulate --model): a fresh navmesh of the building (its
// mesh and navigation floors) with the boxes added as solids, built by the model stage's
// BuildNavMesh for a robot one navmesh cell wider than the plan's, so that a passage within
// the discretisation of either navmesh does not count as open. A stop is reachable when that
// navmesh has floor within reach_tolerance_m of its base in the start's part. Nothing here
// shares code with the execution navmesh (core/execution/obstacle_navmesh.h) beyond Recast.
//
// Thread safety: functions of their arguments.
#ifndef COVPLAN_CORE_EXECUTION_OBSTACLE_TRUTH_H_
#define COVPLAN_CORE_EXECUTION_OBSTACLE_TRUTH_H_

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/model_bundle.h"
#include "core/util/context.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

struct BoxObstacle {
  Eigen::Vector3f lo, hi;                         // axis-aligned, model frame
  bool Contains(const Eigen::Vector3f& p) const;  // p's x-y inside, p.z within 0.5 m below..top
};

// The fresh navmesh of the building with the boxes, for the robot one cell wider.
absl::StatusOr<std::unique_ptr<NavMesh>> NavMeshWithBoxes(const ModelBundle& bundle,
                                                          const std::vector<BoxObstacle>& boxes,
                                                          Context& ctx);

// Per viewpoint of the plan: 1 when reachable with the boxes.
absl::StatusOr<std::vector<char>> ReachableWithBoxes(const ModelBundle& bundle,
                                                     const v1::Plan& plan,
                                                     const std::vector<BoxObstacle>& boxes,
                                                     float reach_tolerance_m, Context& ctx);

// What a lidar sees of a box: points on its four sides every spacing_m, from 0.25 m up.
std::vector<Eigen::Vector3f> BoxSides(const BoxObstacle& box, float spacing_m = 0.1f);

}  // namespace covplan

#endif  // COVPLAN_CORE_EXECUTION_OBSTACLE_TRUTH_H_
