// The viewpoint stage (paper §III-B to §III-D), stated whole:
//
//   ModelBundle + start --GenerateCandidates--> candidates (reachable navmesh, seeded, N yaws)
//     --ComputeRewards (check chain, parallel)--> visible target set per candidate
//     --FindUnreachableParts--> cut-off floor and what it would see (the coverage report)
//     --RefineCandidates (mip only: rings of candidates around quick covers' stops)-->
//     --SelectViewpoints (set cover: greedy with a min reward, or mip at a coverage target)-->
//       viewpoints in selection order
//
// Every random choice takes request.seed; the same request on the same bundle gives the same
// viewpoints for any thread count (mip: unless its time limit stops the search, cover_mip.h;
// the plan then warns).
#ifndef COVPLAN_CORE_VIEWPOINTS_VIEWPOINT_STAGE_H_
#define COVPLAN_CORE_VIEWPOINTS_VIEWPOINT_STAGE_H_

#include <memory>
#include <optional>

#include "core/viewpoints/candidate_generator.h"
#include "core/viewpoints/candidate_refinement.h"
#include "core/viewpoints/set_cover.h"
#include "core/viewpoints/unreachable_parts.h"
#include "core/viewpoints/visibility.h"
#include "covplan/v1/profiles.pb.h"

namespace covplan {

struct ViewpointRequest {
  std::optional<Eigen::Vector3f> start;  // none: DefaultStart
  v1::SensorProfile sensor;
  CandidateOptions candidates;
  VisibilityOptions visibility;
  SelectionOptions selection;
  // mip: candidates added around quick covers' stops before it solves (candidate_refinement.h).
  RefinementOptions refinement;
  uint32_t mask_points = 20000;
  uint64_t seed = 0;  // copied into candidates, refinement and selection
};

struct ViewpointResult {
  Eigen::Vector3f start_requested;
  bool start_defaulted = false;
  CandidateSet candidates;
  RewardResult rewards;
  std::vector<uint64_t> reachable;           // navmesh polygons reachable from the start
  std::vector<UnreachablePart> unreachable;  // walkable parts cut off from it, largest first
  Selection selection;
  double self_mask_blocked_fraction = 0;
  // The self-occlusion mask the reward stage used (null without the self_mask check), for the
  // refinement's candidates; immutable, so copies of the result share it.
  std::shared_ptr<const SelfOcclusionMask> self_mask;
  // Of candidates.candidates, the last refined_candidates were added by the mip selector's
  // refinement, in refinement_rounds_run rounds (candidate_refinement.h).
  size_t refined_candidates = 0;
  int refinement_rounds_run = 0;
};

SensorModel ToSensorModel(const v1::SensorProfile& sensor);
Pose3 MountPose(const v1::RobotProfile& robot);

// The robot comes from the bundle's conversion parameters (its navmesh was built for it).
absl::StatusOr<ViewpointResult> ComputeViewpoints(const ModelBundle& bundle,
                                                  const ViewpointRequest& request, Context& ctx);

// The two halves of ComputeViewpoints, for sweeps: candidates and rewards depend on the start,
// sensor, candidate options, checks and seed; the selection on the selection options, and with
// the mip selector's refinement also on the sensor, checks, mask points, refinement options and
// seed: SelectOnly appends the refined candidates and their sets to `result`, so one reward
// computation serves every selection of a sweep when each selects from its own copy (a second
// SelectOnly on the same result would refine on top of the first).
absl::StatusOr<ViewpointResult> ComputeRewardsOnly(const ModelBundle& bundle,
                                                   const ViewpointRequest& request, Context& ctx);
absl::Status SelectOnly(const ModelBundle& bundle, const ViewpointRequest& request,
                        ViewpointResult& result, Context& ctx);

}  // namespace covplan

#endif  // COVPLAN_CORE_VIEWPOINTS_VIEWPOINT_STAGE_H_
