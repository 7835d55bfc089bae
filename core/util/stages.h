// The pipeline's stages by name (docs/ARCHITECTURE.md): the names a Context's timers, progress
// and cancellation carry. One table: core names its stages from it, the server weights a job's
// progress by it, the CLI and the benchmarks list the stages from it. Plain data; thread-safe.
#ifndef COVPLAN_CORE_UTIL_STAGES_H_
#define COVPLAN_CORE_UTIL_STAGES_H_

#include <string_view>

namespace covplan::stages {

// The model stage (paper §III-A), in order; kCacheLoad is a bundle found in the cache instead.
inline constexpr std::string_view kLoad = "load";
inline constexpr std::string_view kStoreys = "storeys";
inline constexpr std::string_view kNavmesh = "navmesh";
inline constexpr std::string_view kTargets = "targets";
inline constexpr std::string_view kOccupancy = "occupancy";
inline constexpr std::string_view kDistanceField = "distance_field";
inline constexpr std::string_view kRayScene = "ray_scene";
inline constexpr std::string_view kCacheLoad = "cache_load";
// A plan (paper §III-B to §III-E), in order.
inline constexpr std::string_view kCandidates = "candidates";
inline constexpr std::string_view kReward = "reward";
inline constexpr std::string_view kReachability = "reachability";
inline constexpr std::string_view kSelection = "selection";
inline constexpr std::string_view kMission = "mission";  // objective mission_time only
inline constexpr std::string_view kTspCosts = "tsp_costs";
inline constexpr std::string_view kTspOrder = "tsp_order";
inline constexpr std::string_view kRoute = "route";
// A sweep job: its rows' plans, as one stage.
inline constexpr std::string_view kSweep = "sweep";

struct PlanStage {
  std::string_view name;
  double share;  // of a planning job's usual time (progress weights; they add up to 1)
};

inline constexpr std::string_view kModelStages[] = {kLoad,      kStoreys,       kNavmesh, kTargets,
                                                    kOccupancy, kDistanceField, kRayScene};
inline constexpr PlanStage kPlanStages[] = {
    {kCandidates, 0.05}, {kReward, 0.68},   {kReachability, 0.10}, {kSelection, 0.05},
    {kMission, 0.02},    {kTspCosts, 0.03}, {kTspOrder, 0.05},     {kRoute, 0.02}};

// A stage of the model stage's table, or kCacheLoad.
bool IsModelStage(std::string_view name);

// How much of a planning job is done at `fraction` (0 to 1) of its stage `name`: the shares of
// the plan stages before it plus `fraction` of its own; for kSweep, `fraction` itself; 0 for a
// name not in the table.
double PlanFractionDone(std::string_view name, double fraction);

}  // namespace covplan::stages

#endif  // COVPLAN_CORE_UTIL_STAGES_H_
