// The planner's front door, stated whole (paper §III, all stages):
//
//   ModelBundle + PlanRequest
//     --ComputeViewpoints--> viewpoints (candidates, reward, selection)
//     --ImproveMissionTime (objective mission_time)--> stops moved or dropped, coverage held
//     --base waypoints, snapped to the navmesh--> stops (the start first)
//     --ComputePathCosts (one Dijkstra per stop, parallel)--> cost matrix     "tsp_costs"
//     --SolveTsp (open path from the start)--> visiting order                   "tsp_order"
//     --BuildRoute (Detour straight paths)--> route polyline and length         "route"
//     --BuildCoverageReport--> what is covered, what is not and why (coverage_report.h)
//     --> v1::Plan (viewpoints in visiting order, route, metrics, coverage, warnings)
//
// The same request on the same bundle gives the same plan (every random choice is seeded).
#ifndef COVPLAN_CORE_PLAN_PLAN_BUILDER_H_
#define COVPLAN_CORE_PLAN_PLAN_BUILDER_H_

#include <optional>

#include "core/route/route_builder.h"
#include "core/route/tsp.h"
#include "core/viewpoints/viewpoint_stage.h"
#include "covplan/v1/plan.pb.h"

namespace covplan {

enum class Objective { kStops, kMissionTime };

struct PlanRequest {
  std::string project_id;
  ViewpointRequest viewpoints;
  TspOptions tsp;
  // kMissionTime: after the selection, ImproveMissionTime (mission_time.h) moves or drops stops
  // while the coverage target holds. The mission time is reported for both.
  Objective objective = Objective::kStops;
  double scan_time_s = 0;  // per stop
  double speed_mps = 1.0;  // driving
  // The robot map the robot-stack exports are in (robot_exports.h); none: the plan's frame.
  std::optional<v1::MapAlignment> map_alignment;
};

struct PlanResult {
  v1::Plan plan;
  ViewpointResult viewpoints;
  Route route;
  std::vector<uint32_t> visiting_order;  // indices into viewpoints.selection.chosen
};

absl::StatusOr<PlanResult> BuildPlan(const ModelBundle& bundle, const PlanRequest& request,
                                     Context& ctx);

// The same from rewards computed before (ComputeRewardsOnly with this request's start, sensor,
// candidate options, checks and seed): selection (with the mip selector's candidate refinement,
// on this copy of the rewards), order and route. For sweeps.
absl::StatusOr<PlanResult> BuildPlanFromRewards(const ModelBundle& bundle,
                                                const PlanRequest& request, ViewpointResult rewards,
                                                Context& ctx);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_PLAN_BUILDER_H_
