// The route (paper §III-E): the navmesh straight paths between consecutive waypoints in tour
// order, concatenated, with the index of every waypoint on it and the total length. Each leg is
// Detour's A* corridor + funnel path, so the route follows floors, ramps and stairs.
#ifndef COVPLAN_CORE_ROUTE_ROUTE_BUILDER_H_
#define COVPLAN_CORE_ROUTE_ROUTE_BUILDER_H_

#include <vector>

#include "absl/status/statusor.h"
#include "core/model/navmesh.h"

namespace covplan {

struct Route {
  std::vector<Eigen::Vector3f> points;
  std::vector<uint32_t> waypoint_index;  // points[waypoint_index[k]] is stop k of the order
  std::vector<double> leg_length_m;      // leg k ends at stop k (leg 0 is empty: the start)
  double length_m = 0;
};

// stops[0] is the start; the route visits stops in the given order.
absl::StatusOr<Route> BuildRoute(const NavMesh& navmesh, const std::vector<NavPoint>& stops);

}  // namespace covplan

#endif  // COVPLAN_CORE_ROUTE_ROUTE_BUILDER_H_
