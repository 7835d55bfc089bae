// Path lengths between all waypoints and the start (paper §III-E, "TSP costs"): one
// single-source Dijkstra per point over the navmesh graph (NavMesh::Graph), run in parallel,
// instead of one planner call per pair (the original's n(n-1)/2 mesh-planner calls, 107 s /
// 356 s in the paper). Unreachable pairs are kInfinity and listed; never straight lines.
#ifndef COVPLAN_CORE_ROUTE_PATH_COSTS_H_
#define COVPLAN_CORE_ROUTE_PATH_COSTS_H_

#include <string_view>
#include <utility>
#include <vector>

#include "core/model/navmesh.h"
#include "core/route/tsp.h"
#include "core/util/context.h"
#include "core/util/stages.h"

namespace covplan {

struct PathCosts {
  CostMatrix costs{0};
  std::vector<std::pair<uint32_t, uint32_t>> unreachable;  // i < j
};

// Progress and cancellation go under `stage` (the mission search computes its costs in its own
// stage).
PathCosts ComputePathCosts(const NavMesh& navmesh, const std::vector<NavPoint>& points,
                           Context& ctx, std::string_view stage = stages::kTspCosts);

}  // namespace covplan

#endif  // COVPLAN_CORE_ROUTE_PATH_COSTS_H_
