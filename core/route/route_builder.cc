#include "core/route/route_builder.h"

namespace covplan {

absl::StatusOr<Route> BuildRoute(const NavMesh& navmesh, const std::vector<NavPoint>& stops) {
  Route r;
  if (stops.empty()) return r;
  r.points.push_back(stops[0].position);
  r.waypoint_index.push_back(0);
  r.leg_length_m.push_back(0.0);
  for (size_t k = 1; k < stops.size(); ++k) {
    auto leg = navmesh.StraightPath(stops[k - 1], stops[k]);
    if (!leg.ok()) return leg.status();
    double length = 0;
    // The leg starts where the previous one ended; skip its first point.
    for (size_t i = 1; i < leg->size(); ++i) {
      length += ((*leg)[i] - r.points.back()).norm();
      r.points.push_back((*leg)[i]);
    }
    if (leg->size() < 2) r.points.push_back(stops[k].position);  // same spot as the last stop
    r.waypoint_index.push_back(static_cast<uint32_t>(r.points.size() - 1));
    r.leg_length_m.push_back(length);
    r.length_m += length;
  }
  return r;
}

}  // namespace covplan
