// Mission time as the objective: what a site pays for is the robot's time, route length / speed
// plus stops × the sensor's scan time (a terrestrial laser scan takes minutes, a 360° photo
// seconds), not the stop count alone. The search below only drops stops and shortens legs, both
// of which lower the mission time at any scan time; it does not yet add a stop to save route, so
// scan_time_s does not change its decisions.
//
//   MissionTime          route_m / speed_mps + stops × scan_time_s.
//   ImproveMissionTime   local search over a selection and its tour, coverage held at
//                        `required` targets: drop a stop the others make redundant, or move a
//                        stop to one of the candidates near it when that shortens its legs of the
//                        tour; in passes along the tour (a moved stop keeps its place, a dropped
//                        one leaves it), the order solved again after each pass (kept if
//                        shorter), until a pass changes nothing (at most 10). Leg lengths are
//                        navmesh path lengths (one Dijkstra per stop and alternative,
//                        path_costs.h).
//
// The search judges its moves on its own tours; the plan builder orders both selections as the
// plan does and keeps the searched one only when its mission is faster (plan_builder.cc).
//
// Deterministic for a given input (the TSP is seeded). Pure function of its arguments.
#ifndef COVPLAN_CORE_PLAN_MISSION_TIME_H_
#define COVPLAN_CORE_PLAN_MISSION_TIME_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/model/model_bundle.h"
#include "core/route/tsp.h"
#include "core/util/context.h"
#include "core/viewpoints/candidate_generator.h"
#include "core/viewpoints/visibility_sets.h"

namespace covplan {

inline double MissionTime(double route_m, size_t stops, double speed_mps, double scan_time_s) {
  return route_m / speed_mps + static_cast<double>(stops) * scan_time_s;
}

struct MissionOptions {
  double speed_mps = 1.0;
  double scan_time_s = 0;
  int alternatives = 16;  // candidates near each stop it may move to
  TspOptions tsp;
};

struct MissionSearch {
  std::vector<uint32_t> chosen;  // candidate indices
  int dropped = 0, moved = 0;
  double mission_time_before_s = 0, mission_time_after_s = 0;  // on the search's tours
};

// `visible[c]` = sorted targets candidate c sees; `chosen` covers at least `required` of them.
absl::StatusOr<MissionSearch> ImproveMissionTime(const ModelBundle& bundle,
                                                 const CandidateSet& candidates,
                                                 const VisibilitySets& visible, size_t target_count,
                                                 const std::vector<uint32_t>& chosen,
                                                 size_t required, const MissionOptions& options,
                                                 Context& ctx);

}  // namespace covplan

#endif  // COVPLAN_CORE_PLAN_MISSION_TIME_H_
